"""GridWorld: action order, walls, wind, 8 moves, hazards, slip, the exact model P, errors."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.maps import load_map, parse_ascii_map
from rlnav_edu.worlds.grid import GridWorld, perpendicular_moves

UP, RIGHT, DOWN, LEFT, UP_RIGHT, DOWN_RIGHT, DOWN_LEFT, UP_LEFT = range(8)


def world(text: str, **kwargs) -> GridWorld:
    env = GridWorld(parse_ascii_map(text.strip("\n")), **kwargs)
    env.reset(seed=0)
    return env


def place(env: GridWorld, row: int, col: int) -> None:
    env.s = row * env.n_cols + col


def cell(env: GridWorld, state: int) -> tuple[int, int]:
    return divmod(state, env.n_cols)


# ------------------------------------------------------------- cliff basics
def test_cliff_layout_action_order_and_observation_index():
    env = gym.make("rlnav_edu/CliffWalking-v0")
    obs, info = env.reset(seed=1)
    assert obs == 3 * 12 + 0 and type(obs) is int
    assert info == {"prob": 1.0, "is_success": False, "collision": False}
    assert env.action_space.n == 4 and env.observation_space.n == 48
    obs, reward, terminated, truncated, info = env.step(UP)
    assert (obs, reward, terminated, truncated) == (2 * 12 + 0, -1.0, False, False)
    obs, *_ = env.step(RIGHT)
    assert obs == 2 * 12 + 1
    obs, *_ = env.step(LEFT)
    assert obs == 2 * 12 + 0
    obs, *_ = env.step(DOWN)
    assert obs == 3 * 12 + 0


def test_wall_and_border_leave_agent_in_place_and_report_collision():
    env = gym.make("rlnav_edu/CliffWalking-v0").unwrapped
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(LEFT)  # off the west border
    assert (obs, reward, terminated, info["collision"]) == (36, -1.0, False, True)
    obs, reward, _, _, info = env.step(DOWN)  # off the south border
    assert obs == 36 and info["collision"] is True
    _, _, _, _, info = env.step(UP)
    assert info["collision"] is False
    env4 = world("S#G", rewards={"step": -2.0})
    obs, reward, _, _, info = env4.step(RIGHT)  # into a wall
    assert (obs, reward, info["collision"]) == (0, -2.0, True)


def test_cliff_restarts_without_ending_the_episode():
    env = gym.make("rlnav_edu/CliffWalking-v0").unwrapped
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(RIGHT)
    assert (obs, reward, terminated, info["is_success"]) == (36, -100.0, False, False)
    place(env, 2, 5)
    obs, reward, terminated, _, _ = env.step(DOWN)
    assert (obs, reward, terminated) == (36, -100.0, False)


def test_goal_terminates_with_the_last_step_costing_minus_one():
    env = gym.make("rlnav_edu/CliffWalking-v0").unwrapped
    env.reset(seed=0)
    place(env, 2, 11)
    obs, reward, terminated, truncated, info = env.step(DOWN)
    assert (obs, reward, terminated, truncated) == (47, -1.0, True, False)
    assert info["is_success"] is True and info["collision"] is False


def test_hazard_terminate_mode_ends_the_episode_in_the_hazard():
    grid = load_map("cliff")
    env = GridWorld(grid.replace(meta={**grid.meta, "hazard": "terminate"}))
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(RIGHT)
    assert (obs, reward, terminated, info["is_success"]) == (37, -100.0, True, False)
    assert env.P[37][UP] == [(1.0, 37, 0.0, True)]


def test_frozen_lake_holes_terminate_with_zero_reward():
    env = gym.make("rlnav_edu/FrozenLake4x4-v0").unwrapped
    # state 4 = (1, 0); its right neighbour 5 is a hole
    outcomes = {next_state: (reward, terminated) for _, next_state, reward, terminated in env.P[4][RIGHT]}
    assert outcomes[5] == (0.0, True)
    outcomes = {(next_state, reward, terminated): p for p, next_state, reward, terminated in env.P[14][RIGHT]}
    assert outcomes == {(15, 1.0, True): pytest.approx(1 / 3), (10, 0.0, False): pytest.approx(1 / 3),
                        (14, 0.0, False): pytest.approx(1 / 3)}  # goal, up, blocked down


# ------------------------------------------------------------------- wind
def test_windy_gridworld_wind_of_the_column_before_the_move():
    env = gym.make("rlnav_edu/WindyGridworld-v0").unwrapped
    env.reset(seed=0)
    wind = (0, 0, 0, 1, 1, 1, 2, 2, 1, 0)
    assert env.map.wind == wind
    cases = [  # (from cell, action) -> to cell, worked by hand from Example 6.5
        ((3, 2), RIGHT, (3, 3)),   # column 2 has no wind; column 3's wind acts only next step
        ((3, 3), RIGHT, (2, 4)),   # wind 1 of column 3
        ((3, 6), RIGHT, (1, 7)),   # wind 2 of column 6
        ((4, 7), LEFT, (2, 6)),    # wind 2 of column 7, moving back
        ((1, 6), UP, (0, 6)),      # up 1 + wind 2, stopped by the top border after one cell
        ((0, 7), DOWN, (0, 7)),    # down 1, wind 2 pushes back to the top
        ((4, 8), LEFT, (3, 7)),    # wind 1 of column 8 lands on the goal
        ((6, 9), DOWN, (6, 9)),    # south border, no wind
    ]
    for (row, col), action, expected in cases:
        place(env, row, col)
        obs, *_ = env.step(action)
        assert cell(env, obs) == expected, ((row, col), action)
    place(env, 0, 7)
    *_, info = env.step(DOWN)
    assert info["collision"] is False  # the wind stopping at the border is no collision
    place(env, 4, 8)
    _, _, terminated, _, info = env.step(LEFT)
    assert terminated and info["is_success"]


def test_wind_stops_at_a_wall():
    text = "wind: 0 3 0\n\n.#.\n...\nS.G\n"
    env = world(text)
    place(env, 2, 1)
    obs, _, terminated, _, _ = env.step(RIGHT)  # onto the goal's column; column 1's wind 3 lifts it
    assert cell(env, obs) == (0, 2) and not terminated  # 2 cells up to the border: the goal is missed
    place(env, 2, 0)
    obs, *_ = env.step(RIGHT)  # column 0 has no wind
    assert cell(env, obs) == (2, 1)
    place(env, 2, 1)
    obs, *_ = env.step(DOWN)  # blocked by the border, then wind 3 stopped by the wall at (0, 1)
    assert cell(env, obs) == (1, 1)


# ---------------------------------------------------------------- 8 moves
def test_diagonal_moves_and_the_no_corner_cutting_rule():
    env = world("S.#\n...\n..G", moves=8)
    assert env.action_space.n == 8
    place(env, 1, 1)
    obs, _, _, _, info = env.step(UP_RIGHT)  # into the wall at (0, 2)
    assert cell(env, obs) == (1, 1) and info["collision"]
    place(env, 0, 1)
    obs, _, _, _, info = env.step(DOWN_RIGHT)  # (1, 2) free but side (0, 2) occupied: corner cut
    assert cell(env, obs) == (0, 1) and info["collision"]
    place(env, 1, 1)
    obs, reward, terminated, _, info = env.step(DOWN_RIGHT)
    assert cell(env, obs) == (2, 2) and terminated and reward == -1.0 and not info["collision"]
    place(env, 1, 1)
    assert cell(env, env.step(UP_LEFT)[0]) == (0, 0)
    place(env, 1, 1)
    assert cell(env, env.step(DOWN_LEFT)[0]) == (2, 0)
    place(env, 2, 0)
    obs, _, _, _, info = env.step(DOWN_LEFT)  # off the map
    assert cell(env, obs) == (2, 0) and info["collision"]
    place(env, 1, 2)
    obs, _, _, _, info = env.step(UP_LEFT)  # side (0, 2) is the wall
    assert cell(env, obs) == (1, 2) and info["collision"]


def test_perpendicular_moves():
    assert perpendicular_moves(UP) == (LEFT, RIGHT)
    assert perpendicular_moves(RIGHT) == (UP, DOWN)
    assert perpendicular_moves(UP_RIGHT) == (UP_LEFT, DOWN_RIGHT)
    for action in range(4):  # gymnasium's FrozenLake uses (a - 1) % 4 and (a + 1) % 4
        assert set(perpendicular_moves(action)) == {(action - 1) % 4, (action + 1) % 4}


# ------------------------------------------------------------- the model P
def test_absorbing_states():
    env = world("S#C\n...\n..G", moves=8)
    for state in (1, 2, 8):  # wall, hazard (restart mode: never occupied), goal
        for action in range(8):
            assert env.P[state][action] == [(1.0, state, 0.0, True)]
    assert all(next_state != 2 for a in range(8) for _, next_state, _, _ in env.P[5][a])


@pytest.mark.parametrize("kwargs", [
    {"map": "four-rooms", "slip": 0.3, "moves": 8},
    {"map": "windy", "slip": 0.2, "slip_model": "perpendicular"},
    {"map": "frozen-8x8", "slip": 0.5, "moves": 8, "slip_model": "perpendicular"},
])
def test_model_probabilities_sum_to_one_and_stay_in_range(kwargs):
    env = GridWorld(**kwargs)
    n = env.observation_space.n
    for s in range(n):
        for a in range(env.action_space.n):
            outcomes = env.P[s][a]
            assert math.isclose(sum(p for p, *_ in outcomes), 1.0, abs_tol=1e-12)
            assert all(0 <= next_state < n and p > 0 for p, next_state, _, _ in outcomes)
            assert len({o[1:] for o in outcomes}) == len(outcomes)  # merged, no duplicates


def test_model_equals_gymnasium_frozen_lake():
    ours = gym.make("rlnav_edu/FrozenLake4x4-v0").unwrapped
    theirs = gym.make("FrozenLake-v1").unwrapped
    to_theirs = {UP: 3, RIGHT: 2, DOWN: 1, LEFT: 0}  # FrozenLake: 0 left, 1 down, 2 right, 3 up
    for s in range(16):
        for a in range(4):
            expected: dict[tuple, float] = {}
            for p, next_state, reward, terminated in theirs.P[s][to_theirs[a]]:
                key = (next_state, float(reward), bool(terminated))
                expected[key] = expected.get(key, 0.0) + p
            got = {(ns, r, t): p for p, ns, r, t in ours.P[s][a]}
            assert got.keys() == expected.keys(), (s, a)
            for key, p in expected.items():
                assert got[key] == pytest.approx(p, abs=1e-15)


def test_model_equals_gymnasium_cliff_walking_on_every_state_the_agent_can_occupy():
    ours = gym.make("rlnav_edu/CliffWalking-v0").unwrapped
    theirs = gym.make("CliffWalking-v1").unwrapped
    for s in list(range(37)):  # rows 0-2 and the start; cliff cells and the goal are absorbing here
        for a in range(4):
            assert ours.P[s][a] == [(float(p), int(ns), float(r), bool(t)) for p, ns, r, t in theirs.P[s][a]]


@pytest.mark.parametrize(("kwargs", "cases"), [
    ({"map": "frozen-4x4", "slip": 2 / 3, "slip_model": "perpendicular",
      "rewards": {"step": 0, "goal": 1, "hazard": 0}}, [(14, RIGHT), (9, DOWN), (0, LEFT)]),
    ({"map": "four-rooms", "slip": 0.4, "moves": 8}, [(14, DOWN_RIGHT), (27, UP), (40, LEFT)]),
    ({"map": "windy", "slip": 0.3, "slip_model": "uniform"}, [(36, RIGHT), (7, UP)]),
])
def test_model_agrees_with_sampled_step_frequencies(kwargs, cases):
    """Sampled frequencies against P: each outcome's count is Binomial(N, p), so
    ``|freq - p| <= 5 sqrt(p(1 - p) / N)`` fails by chance with probability < 6e-7
    per outcome (the test is seeded, so it is deterministic anyway)."""
    env = GridWorld(**kwargs)
    env.reset(seed=2024)
    n_samples = 20_000
    for state, action in cases:
        expected = {(ns, r, t): p for p, ns, r, t in env.P[state][action]}
        assert len(expected) > 1, "pick a state-action pair with a random outcome"
        counts = dict.fromkeys(expected, 0)
        for _ in range(n_samples):
            env.s = state
            obs, reward, terminated, _, info = env.step(action)
            key = (obs, reward, terminated)
            assert key in expected, f"step gave {key}, which P[{state}][{action}] does not list"
            assert info["prob"] <= expected[key] + 1e-12
            counts[key] += 1
        for key, p in expected.items():
            sigma = math.sqrt(p * (1 - p) / n_samples)
            assert abs(counts[key] / n_samples - p) <= 5 * sigma, (state, action, key)


def test_step_follows_P_for_deterministic_and_absorbing_states():
    env = GridWorld("cliff")
    env.reset(seed=0)
    for s in range(48):
        for a in range(4):
            env.s = s
            obs, reward, terminated, _, info = env.step(a)
            assert env.P[s][a] == [(1.0, obs, reward, terminated)]
            assert info["prob"] == 1.0


# ---------------------------------------------------------- determinism
def rollout(env, seed, n_steps=300):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for action in rng.integers(0, env.action_space.n, n_steps):
        obs, reward, terminated, truncated, _ = env.step(action)
        trace.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            trace.append(env.reset()[0])
    return trace


def test_seeded_rollouts_are_identical_and_seeds_matter():
    make = lambda: gym.make("rlnav_edu/FrozenLake4x4-v0")  # noqa: E731
    assert rollout(make(), 7) == rollout(make(), 7)
    assert rollout(make(), 7) != rollout(make(), 8)


def test_state_is_writable_and_used_by_step():
    env = gym.make("rlnav_edu/FourRooms-v0")
    env.reset(seed=0)
    env.unwrapped.s = 2 * 13 + 2
    obs, *_ = env.step(RIGHT)
    assert obs == 2 * 13 + 3


# --------------------------------------------------------------- rendering
def test_ansi_render_marks_the_agent():
    env = gym.make("rlnav_edu/CliffWalking-v0", render_mode="ansi")
    env.reset(seed=0)
    env.step(UP)
    lines = env.render().splitlines()
    assert lines[0].strip() == "(up)"
    assert lines[1:] == ["............", "............", "@...........", "SCCCCCCCCCCG"]


def test_rgb_render_shape_and_agent_colour():
    env = gym.make("rlnav_edu/CliffWalking-v0", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    pixels = env.unwrapped._cell_pixels()
    assert image.shape == (4 * pixels, 12 * pixels, 3) and image.dtype == np.uint8
    centre = image[3 * pixels + pixels // 2, pixels // 2]
    assert tuple(centre) == (30, 80, 200)
    assert tuple(image[3 * pixels + pixels // 2, pixels + pixels // 2]) == (200, 60, 50)  # cliff


def test_check_env_with_every_render_mode():
    for env_id, kwargs in [("rlnav_edu/CliffWalking-v0", {}),
                           ("rlnav_edu/Grid-v0", {"map": "four-rooms", "moves": 8, "slip": 0.2})]:
        env = gym.make(env_id, **kwargs)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped)


# ------------------------------------------------------------------ errors
def test_missing_start_or_goal_is_named():
    with pytest.raises(ValueError, match=r"has no start cell"):
        GridWorld(parse_ascii_map("..G"))
    with pytest.raises(ValueError, match=r"has no goal cell"):
        GridWorld(parse_ascii_map("S.."))
    with pytest.raises(ValueError, match=r"has no start and no goal cell"):
        GridWorld(parse_ascii_map("..."))


def test_occupied_start_is_refused():
    grid = parse_ascii_map("S#G").replace(start=(0, 1))
    with pytest.raises(ValueError, match=r"the start cell \(0, 1\) is occupied"):
        GridWorld(grid)


def test_grid_preset_without_map_says_what_to_pass():
    with pytest.raises(ValueError, match=r"GridWorld needs map=: an OccupancyMap, a bundled map name"):
        gym.make("rlnav_edu/Grid-v0")


def test_generic_preset_takes_options():
    env = gym.make("rlnav_edu/Grid-v0", map="four-rooms", moves=8, slip=0.1, slip_model="perpendicular",
                   rewards={"goal": 10})
    assert env.action_space.n == 8 and env.unwrapped.rewards == {"step": -1.0, "goal": 10.0, "hazard": -100.0}


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"moves": 6}, r"moves=6; expected 4 \(up, right, down, left\) or 8"),
    ({"slip": 1.5}, r"slip=1.5; expected a probability in \[0, 1\]"),
    ({"slip": -0.1}, r"slip=-0.1; expected a probability"),
    ({"slip_model": "diagonal"}, r"slip_model='diagonal'; expected one of uniform, perpendicular"),
    ({"rewards": {"wall": -5}}, r"rewards has unknown key 'wall'; expected some of step, goal, hazard"),
    ({"rewards": {"goal": float("nan")}}, r"rewards\['goal'\] = nan; expected a finite number"),
    ({"render_mode": "human"}, r"render_mode='human'; expected None or one of ansi, rgb_array"),
])
def test_bad_options_are_explained(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GridWorld("cliff", **kwargs)


def test_an_action_outside_the_space_is_refused():
    env = GridWorld("cliff")
    env.reset(seed=0)
    for action in (4, -1):
        with pytest.raises(ValueError, match=rf"action {action} is not in Discrete\(4\); expected 0..3"):
            env.step(action)


def test_unknown_map_name_lists_the_bundled_maps():
    with pytest.raises(FileNotFoundError, match=r"no bundled map named 'clif'.*cliff"):
        GridWorld("clif")


def test_ros_map_world():
    env = GridWorld("lab")
    grid = env.map
    assert env.observation_space.n == grid.n_rows * grid.n_cols == 140 * 200
    obs, _ = env.reset(seed=0)
    assert cell(env, obs) == grid.start
    assert env.render_mode is None


@settings(max_examples=40, deadline=None)
@given(data=st.data(), n_rows=st.integers(1, 5), n_cols=st.integers(2, 6), moves=st.sampled_from([4, 8]),
       slip=st.sampled_from([0.0, 0.25, 2 / 3, 1.0]),
       slip_model=st.sampled_from(["uniform", "perpendicular"]),
       hazard_mode=st.sampled_from(["restart", "terminate"]))
def test_model_properties_on_random_maps(data, n_rows, n_cols, moves, slip, slip_model, hazard_mode):
    kinds = data.draw(st.lists(st.sampled_from(".#C"), min_size=n_rows * n_cols, max_size=n_rows * n_cols))
    chars = np.array(kinds).reshape(n_rows, n_cols)
    chars[0, 0], chars[-1, -1] = "S", "G"
    wind = data.draw(st.lists(st.integers(0, 2), min_size=n_cols, max_size=n_cols))
    text = (f"hazard: {hazard_mode}\nwind: {' '.join(map(str, wind))}\n\n"
            + "\n".join("".join(row) for row in chars))
    env = GridWorld(parse_ascii_map(text), moves=moves, slip=slip, slip_model=slip_model)
    env.reset(seed=0)
    grid = env.map
    absorbing = (grid.occupied | grid.hazards).reshape(-1)
    absorbing[env.goal_state] = True
    for s in range(env.observation_space.n):
        for a in range(moves):
            outcomes = env.P[s][a]
            assert math.isclose(sum(p for p, *_ in outcomes), 1.0, abs_tol=1e-12)
            if absorbing[s]:
                assert outcomes == [(1.0, s, 0.0, True)]
                continue
            for p, next_state, reward, terminated in outcomes:
                into_hazard = bool(grid.hazards.reshape(-1)[next_state])
                assert p > 0 and not grid.occupied.reshape(-1)[next_state]
                assert terminated == (next_state == env.goal_state or into_hazard)
                assert reward in (-1.0, -100.0)
                if hazard_mode == "restart":
                    assert not into_hazard
                else:
                    assert (reward == -100.0) == into_hazard
            env.s = s
            obs, reward, terminated, _, _ = env.step(a)
            assert (obs, reward, terminated) in {o[1:] for o in outcomes}
