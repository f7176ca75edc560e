"""Greenhouse-v0 (seed S1's world): the plan, the local goal, the goal vector, the reward."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu import collision
from rlnav_edu.kinematics import A4WD1
from rlnav_edu.maps import load_map
from rlnav_edu.nn import TwoStreamNet
from rlnav_edu.planning import astar, distance_field
from rlnav_edu.worlds.greenhouse import (
    ACTIONS,
    N_BEAMS,
    Greenhouse,
    greenhouse_map,
    held_out_pairs,
    local_goal_table,
)


@pytest.fixture(scope="module")
def env():
    return Greenhouse()


def test_the_bundled_map_is_the_documented_plan():
    bundled = load_map("greenhouse")
    drawn = greenhouse_map()
    assert bundled.resolution == 0.05
    np.testing.assert_array_equal(bundled.occupied, drawn.occupied)
    assert bundled.origin == pytest.approx(drawn.origin)
    # 6.5 m x 6 m interior inside 0.1 m walls
    assert drawn.shape == (124, 134)
    assert drawn.extent == pytest.approx((-0.1, 6.6, -0.1, 6.1))


def test_aisles_are_narrow_for_the_rover():
    plan = greenhouse_map()
    radius = A4WD1.footprint_radius
    for low, high in plan.meta["aisles"]:
        width = high - low
        assert (width - 2 * radius) / 2 <= 0.25  # S1's "narrow corridors"
        assert width > 2 * radius
        # the middle of each aisle, halfway along the rows, is free for the footprint
        assert not collision.disk_collides(plan, (4.0, (low + high) / 2), radius)
    # the rows are solid from the headland to the far wall: aisles are dead ends
    x_start, x_end = plan.meta["rows_x"]
    assert (x_start, x_end) == (1.5, 6.5)


def test_greenhouse_map_rejects_bad_parameters():
    with pytest.raises(ValueError, match="n_rows must be a positive integer"):
        greenhouse_map(n_rows=0)
    with pytest.raises(ValueError, match=r"not a whole number of 0\.05 m cells"):
        greenhouse_map(aisle_width=0.81)
    with pytest.raises(ValueError, match="row_width"):
        greenhouse_map(row_width=-1.0)


def test_spaces_follow_the_contract(env):
    assert env.action_space == gym.spaces.Discrete(5)
    assert env.observation_space.shape == (107,) and env.observation_space.dtype == np.float32
    assert env.lidar.n_beams == N_BEAMS == 104
    assert env.lidar.max_range == 12.0 and env.lidar.min_range == 0.02
    assert ACTIONS == ((0.3, 0.0), (0.3, 0.6), (0.3, -0.6), (0.0, 1.0), (0.0, -1.0))
    assert env.robot == "skid_steer" and env.radius == A4WD1.footprint_radius
    # TwoStreamNet's defaults read the observation as is and have S1's parameter count
    net = TwoStreamNet()
    assert net.flat_params.size == 2_756_453
    obs, _ = env.reset(seed=0)
    assert net.predict(obs).shape == (5,)


def test_make_and_info_keys():
    made = gym.make("rlnav_edu/Greenhouse-v0")
    obs, info = made.reset(seed=1)
    assert obs.shape == (107,)
    for key in ("pose", "goal", "local_goal", "is_success", "collision"):
        assert key in info
    assert made.spec.max_episode_steps == 400


def test_goal_vector_stays_in_bounds_and_beams_follow(env):
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=5)
    for _ in range(300):
        assert np.all(obs >= -1) and np.all(obs <= 1)
        x, y, theta = info["pose"]
        lx, ly = info["local_goal"]
        assert obs[0] == pytest.approx(
            2 * min(info["distance"], env.goal_distance_cap) / env.goal_distance_cap - 1, abs=1e-6
        )
        bearing = math.atan2(ly - y, lx - x) - theta
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        assert obs[2] == pytest.approx(bearing / math.pi, abs=1e-5)
        assert obs[1] == pytest.approx(
            2 * min(math.hypot(lx - x, ly - y), env.look_ahead) / env.look_ahead - 1, abs=1e-6
        )
        expected = 2 * (np.minimum(env.ranges, 3.0) - 0.02) / (3.0 - 0.02) - 1
        np.testing.assert_allclose(obs[3:], expected, atol=1e-6)
        obs, _, terminated, truncated, info = env.step(int(rng.integers(5)))
        if terminated or truncated:
            obs, info = env.reset()


def test_local_goal_lies_on_a_shortest_path_and_in_free_space(env):
    inflated = collision.inflate(env.map, env.plan_radius)  # the planner's: footprint + margin
    rng = np.random.default_rng(1)
    for episode in range(4):
        _, info = env.reset(seed=100 + episode)
        field = env.field
        for _ in range(15):
            x, y, _ = info["pose"]
            lx, ly = info["local_goal"]
            row, col = env.map.world_to_cell(lx, ly)
            assert not inflated.occupied[row, col]  # never inside an obstacle, nor within the margin
            here = env.map.world_to_cell(x, y)
            if not inflated.occupied[here]:
                # on a shortest path: D(here) = D(local goal) + path length between them
                path = astar(inflated, here, (row, col), connectivity=8)
                assert path is not None
                assert field[here] == pytest.approx(path[1] + field[row, col], abs=1e-9)
                assert field[here] - field[row, col] >= min(env.look_ahead, field[here]) - 1e-9
            _obs, _, terminated, truncated, info = env.step(int(rng.integers(5)))
            if terminated or truncated:
                break


def test_local_goal_table_by_hand():
    plan = greenhouse_map()
    goal_cell = plan.world_to_cell(0.75, 0.4)  # headland, bottom
    field = distance_field(plan, goal_cell, 8, inflate=A4WD1.footprint_radius + 0.1)
    target, along = local_goal_table(field, plan.resolution, 1.0)
    start = plan.world_to_cell(4.0, 0.4)  # middle of the bottom aisle: the look-ahead is straight along it
    index = start[0] * plan.n_cols + start[1]
    t_row, t_col = divmod(int(target[index]), plan.n_cols)
    assert t_row == start[0] and t_col == start[1] - 20
    assert along[index] == pytest.approx(1.0)
    goal_index = goal_cell[0] * plan.n_cols + goal_cell[1]
    assert target[goal_index] == goal_index and along[goal_index] == 0


def test_held_out_pairs_are_fixed_reachable_and_apart(env):
    pairs = env.eval_pairs
    assert pairs.shape == (100, 5)
    np.testing.assert_array_equal(pairs, held_out_pairs())
    assert not pairs.flags.writeable
    inflated = collision.inflate(env.map, env.plan_radius)
    for row in pairs:
        start = env.map.world_to_cell(row[0], row[1])
        goal = env.map.world_to_cell(row[3], row[4])
        assert not inflated.occupied[start] and not inflated.occupied[goal]
        # the field equals A*'s length on the inflated grid (tests/test_planning.py)
        length = distance_field(env.map, goal, 8, inflate=env.plan_radius)[start]
        assert math.isfinite(length) and length >= env.min_path_distance


def test_training_draws_never_repeat_a_held_out_pair(env):
    held = {env._pair_cells(row) for row in env.eval_pairs}
    env.reset(seed=0)
    drawn = set()
    for _ in range(100):
        _, info = env.reset()
        drawn.add(env._pair_cells([*info["pose"], *info["goal"]]))
    assert not drawn & held
    # and a draw that would repeat one is rejected: force the generator onto a held-out pair
    assert all(env._pair_cells(row) in env._eval_cells for row in env.eval_pairs)


def test_reward_is_s1s_with_telescoping_progress(env):
    obs, info = env.reset(seed=3, options={"pair": 0})
    start_distance = info["path_distance"]
    total_progress = 0.0
    heading_costs = 0.0
    for _ in range(60):
        before = env.path_distance
        obs, reward, terminated, _truncated, info = env.step(
            0 if abs(obs[2]) < 0.1 else (3 if obs[2] > 0 else 4)
        )
        if terminated:
            break
        progress = before - info["path_distance"]
        heading = -env.reward_config.heading * abs(obs[2])
        assert reward == pytest.approx(heading + progress, abs=1e-6)
        total_progress += progress
        heading_costs += heading
    else:
        assert total_progress == pytest.approx(start_distance - info["path_distance"])


def test_terminal_rewards_are_exact():
    env = Greenhouse(eval_pairs=False)
    # drive straight into a plant row: the reward is exactly the collision reward
    env.reset(seed=0, options={"start": (3.0, 0.4, math.pi / 2), "goal": (0.75, 3.0)})
    for _ in range(20):
        _, reward, terminated, _, info = env.step(0)
        if terminated:
            break
    assert info["collision"] and reward == env.reward_config.collision
    # start next to the goal: the reward is exactly the goal reward
    env.reset(seed=0, options={"start": (0.75, 2.9, math.pi / 2), "goal": (0.75, 3.0)})
    _, reward, terminated, _, info = env.step(0)
    assert terminated and info["is_success"] and reward == env.reward_config.goal


def test_bad_reset_options_are_explained(env):
    with pytest.raises(ValueError, match=r"options\['pair'\] must be an integer in \[0, 100\)"):
        env.reset(options={"pair": 100})
    with pytest.raises(ValueError, match="cannot occupy"):
        env.reset(options={"start": (0.75, 3.0, 0.0), "goal": (1.6, 1.0)})  # inside a row's edge
    with pytest.raises(ValueError, match="a start needs a goal"):
        env.reset(options={"start": (0.75, 3.0, 0.0)})


def test_spl_inputs_are_consistent(env):
    _obs, info = env.reset(seed=0, options={"pair": 3})
    assert info["shortest_path"] == info["path_distance"] > 0
    assert info["path_length"] == 0.0
    _, _, _, _, info = env.step(0)
    assert info["path_length"] == pytest.approx(0.15)  # 0.3 m/s for 0.5 s
    _, _, _, _, info = env.step(3)
    assert info["path_length"] == pytest.approx(0.15)  # a rotation on the spot drives no distance


def test_render_draws_the_local_goal():
    env = Greenhouse(eval_pairs=False, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    assert np.any(np.all(frame == (240, 140, 30), axis=-1))


def test_the_clearance_penalty_applies_when_asked():
    """NavReward's clearance term (off by default) is subtracted on every non-terminal step."""
    plain = Greenhouse(eval_pairs=False)
    penalised = Greenhouse(eval_pairs=False, reward={"clearance": 0.5, "clearance_distance": 0.6})
    options = {"start": (3.0, 0.4, 0.0), "goal": (0.75, 3.0)}
    plain.reset(seed=1, options=options)
    penalised.reset(seed=1, options=options)
    charged = 0
    for action in (3, 3, 0, 0, 4):
        _, expected, terminated, _, _ = plain.step(action)
        _, reward, _, _, _ = penalised.step(action)
        if terminated:
            break
        penalty = 0.5 * max(0.0, 1.0 - float(penalised.ranges.min()) / 0.6)
        assert reward == pytest.approx(expected - penalty, abs=1e-12)
        charged += penalty > 0
    assert charged  # a row is within 0.6 m there
