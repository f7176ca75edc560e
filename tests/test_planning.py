"""Planning: value/policy iteration against book numbers and gymnasium's own models; A* vs Dijkstra."""

from __future__ import annotations

import heapq
import itertools
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.maps import OccupancyMap, load_map, parse_ascii_map
from rlnav_edu.planning import (
    astar,
    bellman_backup,
    blocked_cells,
    descent_steps,
    distance_counts,
    distance_field,
    distance_field_reference,
    field_from_counts,
    field_path,
    free_moves,
    greedy_policy,
    policy_evaluation,
    policy_iteration,
    tabular_model,
    value_iteration,
)

UP, RIGHT, DOWN, LEFT = range(4)


def model_of(env_id: str, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


# ------------------------------------------------------ hand-computed MDPs
#: Two states: from 0, action 0 stays (r = 1), action 1 ends the episode (r = 5).
TINY = {0: {0: [(1.0, 0, 1.0, False)], 1: [(1.0, 1, 5.0, True)]},
        1: {0: [(1.0, 1, 0.0, True)], 1: [(1.0, 1, 0.0, True)]}}


def test_tiny_mdp_by_hand():
    # gamma = 0.9: staying forever is worth 1 / (1 - 0.9) = 10 > 5, so V*(0) = 10.
    V, Q = value_iteration(TINY, 0.9, theta=1e-12)
    assert V == pytest.approx([10.0, 0.0], abs=1e-9)
    assert Q[0] == pytest.approx([1 + 0.9 * 10.0, 5.0], abs=1e-9)
    # gamma = 0.5: staying is worth 2 < 5.
    V, Q = value_iteration(TINY, 0.5, theta=1e-12)
    assert V == pytest.approx([5.0, 0.0])
    assert greedy_policy(Q)[0] == 1


def test_terminated_transitions_do_not_bootstrap():
    # The terminating move leads to state 0, whose value is 10; it must not be added.
    P = {0: {0: [(1.0, 0, 1.0, False)], 1: [(1.0, 0, 5.0, True)]}}
    _V, Q = value_iteration(P, 0.9, theta=1e-12)
    assert Q[0, 1] == 5.0
    assert bellman_backup(np.array([10.0]), tabular_model(P), 0.9)[0, 1] == 5.0


def test_sweep_history_is_recorded_and_contracts():
    history: list[float] = []
    env = model_of("FrozenLake-v1")
    V, _ = value_iteration(env.P, 0.9, history=history)
    assert history[-1] < 1e-10 <= history[-2]
    ratios = np.array(history[1:]) / np.array(history[:-1])
    assert np.all(ratios <= 0.9 + 1e-9)  # a gamma-contraction in the max norm
    assert value_iteration(env.P, 0.9)[0] == pytest.approx(V, abs=0)  # history changes nothing


# ------------------------------------------------------------ book numbers
def test_cliff_optimal_return_is_minus_13():
    env = model_of("rlnav_edu/CliffWalking-v0")
    V, Q = value_iteration(env.P, 1.0)
    assert V[env.start_state] == -13.0
    # The optimal path runs along the cliff edge: up, 11 x right, down.
    policy = greedy_policy(Q)
    state, steps = env.start_state, []
    while state != env.goal_state:
        steps.append(int(policy[state]))
        (_, state, _, _), = env.P[state][steps[-1]]
    assert steps == [UP] + [RIGHT] * 11 + [DOWN]


def test_windy_gridworld_optimal_return_is_minus_15():
    env = model_of("rlnav_edu/WindyGridworld-v0")
    V, _ = value_iteration(env.P, 1.0)
    assert V[env.start_state] == -15.0


def test_windy_gridworld_with_kings_moves_takes_7_steps():
    env = model_of("rlnav_edu/Grid-v0", map="windy", moves=8)  # Sutton & Barto Exercise 6.9
    V, _ = value_iteration(env.P, 1.0)
    assert V[env.start_state] == -7.0


def test_four_rooms_value_equals_minus_a_star_steps():
    env = model_of("rlnav_edu/FourRooms-v0")
    V, _ = value_iteration(env.P, 1.0)
    path, length = astar(env.map, env.map.start, env.map.goal)
    assert -V[env.start_state] == len(path) - 1 == length  # resolution 1 m, every step costs 1


def test_slip_makes_the_cliff_policy_keep_away_from_the_edge():
    safe = model_of("rlnav_edu/Grid-v0", map="cliff", slip=0.1)
    V, Q = value_iteration(safe.P, 1.0)
    policy = greedy_policy(Q)
    assert policy[safe.start_state] == UP
    assert policy[2 * 12 + 5] == UP  # on the edge row the slippery optimum climbs away
    assert V[safe.start_state] < -13.0


# -------------------------------------------- gymnasium's own models, V*
def test_frozen_lake_preset_has_gymnasium_values():
    ours = model_of("rlnav_edu/FrozenLake4x4-v0")
    theirs = model_of("FrozenLake-v1")
    V_ours, _ = value_iteration(ours.P, 0.99, theta=1e-13)
    V_theirs, _ = value_iteration(theirs.P, 0.99, theta=1e-13)
    np.testing.assert_allclose(V_ours, V_theirs, rtol=0, atol=1e-8)
    assert V_theirs[0] == pytest.approx(0.5420, abs=1e-4)


@pytest.mark.parametrize(("env_id", "kwargs"), [
    ("FrozenLake-v1", {}),
    ("FrozenLake-v1", {"map_name": "8x8"}),
    ("Taxi-v4", {}),
    ("rlnav_edu/WindyGridworld-v0", {}),
])
def test_value_iteration_agrees_with_policy_iteration(env_id, kwargs):
    P = model_of(env_id, **kwargs).P
    gamma = 0.99
    V_vi, Q_vi = value_iteration(P, gamma, theta=1e-12)
    V_pi, Q_pi = policy_iteration(P, gamma)
    # VI stops within theta * gamma / (1 - gamma) ~ 1e-10 of V*; PI is exact up to the solve.
    np.testing.assert_allclose(V_vi, V_pi, rtol=0, atol=1e-8)
    np.testing.assert_allclose(Q_vi, Q_pi, rtol=0, atol=1e-8)
    # Both greedy policies are optimal: evaluating either exactly gives V*.
    V_greedy = policy_evaluation(P, greedy_policy(Q_vi, atol=1e-7), gamma)
    np.testing.assert_allclose(V_greedy, V_pi, rtol=0, atol=1e-7)


def test_policy_iteration_with_gamma_one_needs_a_proper_policy():
    env = model_of("rlnav_edu/CliffWalking-v0")
    # Action 0 (up) everywhere bumps the top wall forever: improper, its value is undefined.
    with pytest.raises(ValueError, match=r"with gamma=1.0 the linear system is singular.*improper"):
        policy_iteration(env.P, 1.0)
    proper = np.full(48, RIGHT)
    proper[np.arange(48) % 12 == 11] = DOWN  # right to the last column, then down to the goal
    proper[36] = UP
    V, _Q = policy_iteration(env.P, 1.0, policy=proper)
    V_vi, _ = value_iteration(env.P, 1.0)
    np.testing.assert_allclose(V, V_vi, atol=1e-9)


def test_policy_iteration_keeps_the_current_action_on_ties():
    # Both actions of state 0 are equally good: the start policy's action 1 is kept.
    P = {0: {0: [(1.0, 1, 1.0, True)], 1: [(1.0, 1, 1.0, True)]},
         1: {0: [(1.0, 1, 0.0, True)], 1: [(1.0, 1, 0.0, True)]}}
    V, Q = policy_iteration(P, 0.9, policy=[1, 1])
    assert Q[0, 0] == Q[0, 1] == 1.0 and V[0] == 1.0


# ------------------------------------------------------------ greedy policy
def test_greedy_policy_breaks_ties_by_the_lowest_index():
    Q = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 2.0], [3.0, 1.0, 3.0 + 1e-12], [0.0, 0.0, 1.0]])
    assert greedy_policy(Q).tolist() == [0, 1, 0, 2]
    assert greedy_policy(Q, atol=0.0).tolist() == [0, 1, 2, 2]


# ------------------------------------------------------------------ errors
def test_planning_errors_are_explained():
    with pytest.raises(ValueError, match=r"gamma=1.5; expected a discount factor in \[0, 1\]"):
        value_iteration(TINY, 1.5)
    with pytest.raises(ValueError, match=r"theta=0; expected a positive convergence threshold"):
        value_iteration(TINY, 0.9, theta=0)
    bad = {0: {0: [(0.5, 0, 1.0, False)]}}
    with pytest.raises(ValueError, match=r"P\[0\]\[0\] probabilities sum to 0.5; expected 1"):
        value_iteration(bad, 0.9)
    with pytest.raises(ValueError, match=r"P\[0\]\[0\] is empty"):
        value_iteration({0: {0: []}}, 0.9)
    with pytest.raises(ValueError, match=r"next_state outside 0..0"):
        value_iteration({0: {0: [(1.0, 3, 0.0, True)]}}, 0.9)
    with pytest.raises(ValueError, match=r"did not converge in 50 sweeps"):
        value_iteration({0: {0: [(1.0, 0, -1.0, False)]}}, 1.0, max_sweeps=50)
    with pytest.raises(ValueError, match=r"policy must be 2 actions in 0..1"):
        policy_iteration(TINY, 0.9, policy=[0, 2])
    with pytest.raises(ValueError, match=r"P is empty"):
        value_iteration({}, 0.9)


# ======================================================================= A*
def test_astar_on_an_open_map_by_hand():
    grid = OccupancyMap(np.zeros((3, 3), bool), resolution=0.5)
    path, length = astar(grid, (0, 0), (2, 2), connectivity=4)
    assert length == 2.0 and len(path) == 5 and path[0] == (0, 0) and path[-1] == (2, 2)
    path, length = astar(grid, (0, 0), (2, 2), connectivity=8)
    assert path == [(0, 0), (1, 1), (2, 2)] and length == pytest.approx(math.sqrt(2))
    assert astar(grid, (1, 1), (1, 1)) == ([(1, 1)], 0.0)


def test_astar_does_not_cut_corners():
    grid = parse_ascii_map("S#\n.G")
    path, length = astar(grid, (0, 0), (1, 1), connectivity=8)
    assert path == [(0, 0), (1, 0), (1, 1)] and length == 2.0
    walled = parse_ascii_map("S.#\n#.G\n...")  # both diagonals towards G pass beside a wall
    path, length = astar(walled, (0, 0), (1, 2), connectivity=8)
    assert path == [(0, 0), (0, 1), (1, 1), (1, 2)] and length == 3.0


def test_astar_detour_around_a_wall():
    grid = parse_ascii_map("S.#..\n..#..\n....G")
    path, length = astar(grid, (0, 0), (2, 4), connectivity=4)
    assert length == 6.0 and (2, 2) in path
    path, length = astar(grid, (0, 0), (2, 4), connectivity=8)
    # One diagonal, then straight: (1,1) -> (2,2) would cut the corner of the wall at (1,2),
    # and so would (2,2) -> (1,3).
    assert length == pytest.approx(math.sqrt(2) + 4)


def test_astar_unreachable_and_hazards():
    assert astar(parse_ascii_map("S#G"), (0, 0), (0, 2)) is None
    cliff = load_map("cliff")
    path, length = astar(cliff, cliff.start, cliff.goal)
    assert length == 13.0 and all(not cliff.hazards[c] for c in path)
    path, length = astar(cliff, cliff.start, cliff.goal, avoid_hazards=False)
    assert length == 11.0


def test_astar_on_the_ros_lab_map():
    lab = load_map("lab")
    path, length = astar(lab, lab.start, lab.goal, connectivity=8)
    assert path[0] == lab.start and path[-1] == lab.goal
    assert all(not lab.occupied[c] for c in path)
    straight = math.dist(lab.cell_to_world(*lab.start), lab.cell_to_world(*lab.goal))
    assert straight <= length < 2 * straight
    assert length == pytest.approx(path_length(path, lab.resolution))


def test_astar_errors_are_explained():
    grid = parse_ascii_map("S#G")
    with pytest.raises(ValueError, match=r"connectivity=6; expected 4 or 8"):
        astar(grid, (0, 0), (0, 2), connectivity=6)
    with pytest.raises(ValueError, match=r"goal_cell \(0, 5\) is outside the 1 x 3 map"):
        astar(grid, (0, 0), (0, 5))
    with pytest.raises(ValueError, match=r"start_cell \(0, 1\) is occupied; expected a free cell"):
        astar(grid, (0, 1), (0, 2))
    with pytest.raises(ValueError, match=r"goal_cell \(0, 1\) is a hazard"):
        astar(parse_ascii_map("SCG"), (0, 0), (0, 1))
    with pytest.raises(ValueError, match=r"start_cell='ab'; expected a \(row, col\) pair"):
        astar(grid, "ab", (0, 2))


# ----------------------------------------- A* against Dijkstra ground truth
def path_length(path, resolution):
    return sum(math.dist(a, b) * resolution for a, b in itertools.pairwise(path))


def dijkstra(occupied: np.ndarray, start, goal, connectivity: int) -> float | None:
    """Plain Dijkstra over the same move rules (written independently of A*), in cells."""
    n_rows, n_cols = occupied.shape
    steps = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if connectivity == 8:
        steps += [(-1, -1), (-1, 1), (1, -1), (1, 1)]

    def free(r, c):
        return 0 <= r < n_rows and 0 <= c < n_cols and not occupied[r, c]

    best = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        distance, (r, c) = heapq.heappop(queue)
        if (r, c) == goal:
            return distance
        if distance > best[(r, c)]:
            continue
        for dr, dc in steps:
            if not free(r + dr, c + dc) or (dr and dc and not (free(r + dr, c) and free(r, c + dc))):
                continue
            new = distance + math.hypot(dr, dc)
            if new < best.get((r + dr, c + dc), math.inf):
                best[(r + dr, c + dc)] = new
                heapq.heappush(queue, (new, (r + dr, c + dc)))
    return None


@settings(max_examples=60, deadline=None)
@given(data=st.data(), n_rows=st.integers(2, 9), n_cols=st.integers(2, 9),
       connectivity=st.sampled_from([4, 8]), resolution=st.sampled_from([1.0, 0.05, 0.3]))
def test_astar_matches_dijkstra_on_random_maps(data, n_rows, n_cols, connectivity, resolution):
    cells = data.draw(st.lists(st.booleans(), min_size=n_rows * n_cols, max_size=n_rows * n_cols))
    occupied = np.array(cells).reshape(n_rows, n_cols)
    free_cells = [tuple(map(int, c)) for c in np.argwhere(~occupied)]
    assume(free_cells)
    start = data.draw(st.sampled_from(free_cells))
    goal = data.draw(st.sampled_from(free_cells))
    grid = OccupancyMap(occupied, resolution=resolution)
    result = astar(grid, start, goal, connectivity=connectivity)
    truth = dijkstra(occupied, start, goal, connectivity)
    if truth is None:
        assert result is None
        return
    path, length = result
    assert length == pytest.approx(truth * resolution, rel=1e-12)
    assert path[0] == start and path[-1] == goal
    assert length == pytest.approx(path_length(path, resolution), rel=1e-12)
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1 and not occupied[r1, c1]
        if connectivity == 4:
            assert abs(dr) + abs(dc) == 1
        if dr and dc:
            assert not occupied[r0 + dr, c0] and not occupied[r0, c0 + dc]


# ============================================================ distance fields
@settings(max_examples=60, deadline=None)
@given(data=st.data(), n_rows=st.integers(2, 9), n_cols=st.integers(2, 9),
       connectivity=st.sampled_from([4, 8]), resolution=st.sampled_from([1.0, 0.05, 0.3]))
def test_distance_field_equals_astar_bit_for_bit_on_random_maps(data, n_rows, n_cols, connectivity,
                                                                resolution):
    cells = data.draw(st.lists(st.booleans(), min_size=n_rows * n_cols, max_size=n_rows * n_cols))
    occupied = np.array(cells).reshape(n_rows, n_cols)
    free_cells = [tuple(map(int, c)) for c in np.argwhere(~occupied)]
    assume(free_cells)
    goal = data.draw(st.sampled_from(free_cells))
    grid = OccupancyMap(occupied, resolution=resolution)
    field = distance_field(grid, goal, connectivity)
    assert field.shape == grid.shape and field.dtype == np.float64
    assert np.all(np.isinf(field[occupied]))
    np.testing.assert_array_equal(field, distance_field_reference(grid, goal, connectivity))
    for cell in free_cells:
        result = astar(grid, cell, goal, connectivity=connectivity)
        if result is None:
            assert math.isinf(field[cell])
        else:
            assert field[cell] == result[1]  # exactly: both count straight and diagonal moves


def test_distance_field_by_hand_around_a_wall():
    grid = parse_ascii_map(".....\n.###.\n.....\n")
    field = distance_field(grid, (0, 0), connectivity=8)
    assert field[0, 4] == 4.0
    assert field[2, 0] == 2.0
    # Every diagonal round the wall's ends cuts a wall corner: (1,0) -> (2,1) passes (1,1), and
    # (0,3) -> (1,4) passes (1,3); so the paths are straight moves only.
    assert field[2, 1] == 3.0
    assert field[2, 4] == 6.0
    assert field[1, 4] == 5.0
    assert math.isinf(field[1, 2])
    open_field = distance_field(parse_ascii_map("...\n...\n"), (0, 0), connectivity=8)
    assert open_field[1, 2] == 1.0 + math.sqrt(2.0)
    assert distance_field(parse_ascii_map("...\n...\n"), (0, 0), connectivity=4)[1, 2] == 3.0


def test_distance_field_inflated_equals_astar_on_the_inflated_lab():
    from rlnav_edu import collision

    grid = load_map("lab")
    radius = 0.17
    inflated = collision.inflate(grid, radius)
    free_cells = np.argwhere(~inflated.occupied)
    rng = np.random.default_rng(3)
    goal = tuple(int(v) for v in free_cells[rng.integers(len(free_cells))])
    field = distance_field(grid, goal, 8, inflate=radius)
    assert np.all(np.isinf(field[inflated.occupied]))
    for index in rng.integers(len(free_cells), size=25):
        cell = tuple(int(v) for v in free_cells[index])
        result = astar(inflated, cell, goal, connectivity=8)
        assert (math.isinf(field[cell]) if result is None else field[cell] == result[1])


def test_the_fast_field_is_its_readable_twin_on_the_greenhouse_and_the_hospital():
    """scipy's Dijkstra with the scaled diagonal weight gives the heap Dijkstra's field bit for bit."""
    rng = np.random.default_rng(5)
    for env_id in ("rlnav_edu/Greenhouse-v0", "rlnav_edu/HospitalLobby-v0"):
        env = gym.make(env_id).unwrapped
        free_cells = np.flatnonzero(~blocked_cells(env.map, env.plan_radius).reshape(-1))
        for goal in rng.choice(free_cells, 4, replace=False):
            goal = divmod(int(goal), env.map.n_cols)
            fast = distance_field(env.map, goal, 8, inflate=env.plan_radius)
            twin = distance_field_reference(env.map, goal, 8, inflate=env.plan_radius)
            np.testing.assert_array_equal(fast, twin)


def test_distance_counts_are_the_moves_of_the_field():
    grid = parse_ascii_map(".....\n.#...\n.....\n")
    cells, n_straight, n_diagonal = distance_counts(grid, (0, 0), 8)
    assert cells.tolist() == sorted(set(range(15)) - {6})  # every free cell, ascending
    counts = zip(n_straight.tolist(), n_diagonal.tolist(), strict=True)
    by_cell = dict(zip(cells.tolist(), counts, strict=True))
    assert by_cell[0] == (0, 0) and by_cell[4] == (4, 0)
    assert by_cell[14] == (2, 2)  # (2, 4): right along the top, two diagonals down past the wall's corner
    field = field_from_counts(grid, cells, n_straight, n_diagonal)
    np.testing.assert_array_equal(field, distance_field(grid, (0, 0)))
    # an unreachable cell is left out of the counts and is inf in the field
    walled = parse_ascii_map("..#.\n..#.\n")
    cells, _, _ = distance_counts(walled, (0, 0), 8)
    assert cells.tolist() == [0, 1, 4, 5]
    assert math.isinf(distance_field(walled, (0, 0))[0, 3])


def test_a_map_too_large_for_the_scaled_weight_falls_back_on_the_reference(monkeypatch):
    from rlnav_edu.planning import fields

    grid = load_map("four-rooms")
    goal = tuple(int(v) for v in np.argwhere(~grid.occupied)[10])
    fast = distance_field(grid, goal, 8)
    monkeypatch.setattr(fields, "_MAX_FAST_CELLS", 3)
    grid = load_map("four-rooms")  # a fresh map: the graph built above is cached on the first one
    np.testing.assert_array_equal(distance_field(grid, goal, 8), fast)
    cells, n_straight, n_diagonal = distance_counts(grid, goal, 8)
    np.testing.assert_array_equal(field_from_counts(grid, cells, n_straight, n_diagonal), fast)
    assert grid.cached(("distance_field_graph", 0.0, 8), lambda: "not built") is None  # no scipy graph


def test_the_scaled_diagonal_weight_ranks_paths_as_sqrt_2():
    """The bound behind the fast field: M / 2**31 is within 2**-31 of sqrt(2), M is odd and invertible
    modulo 2**31, and below _MAX_FAST_CELLS cells the weight's error cannot reorder two paths."""
    from rlnav_edu.planning import fields

    assert fields._M % 2 == 1 and fields._M * fields._M_INVERSE % 2**31 == 1
    assert abs(fields._DIAGONAL_WEIGHT - math.sqrt(2)) < 2**-31
    n = fields._MAX_FAST_CELLS
    assert n * abs(fields._DIAGONAL_WEIGHT - math.sqrt(2)) < 1 / ((1 + math.sqrt(2)) * n)
    assert n == 29_824  # the number the docstring quotes


def test_free_moves_are_the_moves_of_astar():
    grid = parse_ascii_map("...\n.#.\n...\n")
    source, target, diagonal = free_moves(grid, 8)
    moves = list(zip(source.tolist(), target.tolist(), diagonal.tolist(), strict=True))
    assert [(t, d) for s, t, d in moves if s == 0] == [(1, False), (3, False)]  # the diagonal to 4 is blocked
    # right before left, and no diagonal: each one would cut the wall's corner
    assert [(t, d) for s, t, d in moves if s == 1] == [(2, False), (0, False)]
    assert sorted(source.tolist()) == source.tolist() and 4 not in source and 4 not in target
    four = free_moves(grid, 4)
    assert not four[2].any() and len(four[0]) == 16
    assert not source.flags.writeable
    with pytest.raises(ValueError, match="connectivity=6"):
        free_moves(grid, 6)


def test_distance_field_errors_are_explained():
    grid = parse_ascii_map("..#\n...\n")
    with pytest.raises(ValueError, match=r"goal_cell \(0, 2\) is occupied"):
        distance_field(grid, (0, 2))
    with pytest.raises(ValueError, match="outside the 2 x 3 map"):
        distance_field(grid, (5, 0))
    with pytest.raises(ValueError, match="connectivity=6"):
        distance_field(grid, (0, 0), connectivity=6)
    with pytest.raises(ValueError, match="inflate must be a radius >= 0"):
        distance_field(grid, (0, 0), inflate=-1.0)
    with pytest.raises(ValueError, match="blocked by the inflation"):
        distance_field(parse_ascii_map(".....\n.....\n....#\n"), (1, 3), inflate=1.2)


def test_descent_steps_walk_a_shortest_path_to_the_goal():
    grid = load_map("four-rooms")
    free_cells = [tuple(map(int, c)) for c in np.argwhere(~grid.occupied)]
    goal = free_cells[len(free_cells) // 2]
    field = distance_field(grid, goal, 8)
    next_cell, step_length = descent_steps(field, grid.resolution)
    assert next_cell[goal[0] * grid.n_cols + goal[1]] == -1
    for cell in free_cells[::7]:
        path, walked = field_path(field, grid.resolution, cell)
        assert path[-1] == goal
        assert walked == pytest.approx(field[cell], abs=1e-9)
        for (r0, c0), (r1, c1) in itertools.pairwise(path):
            assert field[r1, c1] < field[r0, c0]  # strictly downhill, through free cells only
            assert not grid.occupied[r1, c1]
            if r1 != r0 and c1 != c0:
                assert not grid.occupied[r1, c0] and not grid.occupied[r0, c1]
    short, walked = field_path(field, grid.resolution, free_cells[0], max_length=2.0)
    assert walked >= 2.0 or short[-1] == goal
    assert walked - step_length[short[-2][0] * grid.n_cols + short[-2][1]] < 2.0
