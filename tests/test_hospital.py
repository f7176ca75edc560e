"""HospitalLobby-v0 (seed S0's world): the plan, the route, the observation, starts, the reward."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu import collision
from rlnav_edu.maps import load_map
from rlnav_edu.planning import astar, distance_field
from rlnav_edu.worlds.hospital import (
    ACTIONS,
    GOAL,
    OBSTACLE_CORNERS,
    START_REGION,
    VERIFICATION_STARTS,
    HospitalLobby,
    held_out_trips,
    hospital_map,
)
from rlnav_edu.worlds.nav import ACTION_SETS


@pytest.fixture(scope="module")
def env():
    return HospitalLobby()


def test_the_bundled_map_is_the_documented_plan():
    bundled = load_map("hospital_lobby")
    drawn = hospital_map()
    assert bundled.resolution == 0.05
    np.testing.assert_array_equal(bundled.occupied, drawn.occupied)
    assert bundled.origin == pytest.approx(drawn.origin)
    assert drawn.shape == (164, 244)  # 12 m x 8 m inside 0.1 m walls
    assert drawn.extent == pytest.approx((-0.1, 12.1, -0.1, 8.1))
    assert bundled.meta["obstacles"] == [list(c) for c in OBSTACLE_CORNERS]


def test_eight_obstacles_of_four_feet():
    plan = hospital_map()
    assert len(OBSTACLE_CORNERS) == 8 and plan.meta["obstacle_size"] == 1.22
    empty = hospital_map(obstacles=())
    extra = plan.occupied & ~empty.occupied
    assert extra.sum() == 8 * 25 * 25  # each 1.22 m square covers 25 x 25 cells (1.25 m) conservatively
    for x0, y0 in OBSTACLE_CORNERS:
        # the true square's corners and centre are occupied, just outside it is free
        for x, y in ((x0 + 0.01, y0 + 0.01), (x0 + 1.21, y0 + 1.21), (x0 + 0.61, y0 + 0.61)):
            assert plan.occupied[plan.world_to_cell(x, y)]
        assert not plan.occupied[plan.world_to_cell(x0 + 1.26, y0 + 0.6)]
        assert not plan.occupied[plan.world_to_cell(x0 - 0.01, y0 + 0.6)]


def test_hospital_map_rejects_bad_parameters():
    with pytest.raises(ValueError, match=r"not a whole number of 0\.05 m cells"):
        hospital_map(ward_x=9.61)
    with pytest.raises(ValueError, match=r"obstacles\[0\] .* must lie inside"):
        hospital_map(obstacles=((11.5, 1.0),))
    with pytest.raises(ValueError, match="width"):
        hospital_map(width=-1.0)


def test_the_route_curves_and_is_about_10_5_m(env):
    plan = env.map
    field = distance_field(plan, plan.world_to_cell(*GOAL), 8, inflate=env.plan_radius)
    centre = ((START_REGION[0] + START_REGION[1]) / 2, (START_REGION[2] + START_REGION[3]) / 2)
    route = field[plan.world_to_cell(*centre)]
    assert 9.5 <= route <= 11.5
    assert route == pytest.approx(10.565, abs=0.01) == env.shortest_route
    straight = math.dist(centre, GOAL)
    assert route > 1.1 * straight  # it bends around the obstacles
    # a route 0.9 m wide all along exists: the grid inflated by 0.45 m still connects A and B
    wide = distance_field(plan, plan.world_to_cell(*GOAL), 8, inflate=0.45)
    assert math.isfinite(wide[plan.world_to_cell(*centre)])
    # and the straight line A -> B is blocked for the footprint
    points = np.linspace(centre, GOAL, 200)
    assert np.any(collision.disk_collides(plan, points, env.radius))


def test_spaces_follow_the_contract(env):
    assert env.action_space == gym.spaces.Discrete(8)
    assert ACTIONS == ACTION_SETS["s0"] == env.commands
    assert env.observation_space.shape == (30,) and env.observation_space.dtype == np.float32
    assert env.lidar.n_beams == 24 and env.lidar.max_range == 3.5 and env.lidar.min_range == 0.12
    assert env.radius == 0.23 and env.dt == 0.25 and env.robot == "diff_drive"
    assert env.goal_tolerance == 0.3 and env.max_steps == 600
    made = gym.make("rlnav_edu/HospitalLobby-v0")
    obs, info = made.reset(seed=1)
    assert obs.shape == (30,)
    for key in ("pose", "goal", "is_success", "collision", "distance", "steps", "local_goal",
                "path_distance", "shortest_path", "path_length", "time_s"):
        assert key in info
    assert made.spec.max_episode_steps == 600


def test_observation_is_nav_v0s_then_the_local_goal(env):
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=5)
    diagonal = math.hypot(env.map.width, env.map.height)
    for _ in range(300):
        assert np.all(obs >= -1) and np.all(obs <= 1)
        x, y, theta = info["pose"]
        np.testing.assert_allclose(obs[:24], 2 * (env.ranges - 0.12) / (3.5 - 0.12) - 1, atol=1e-6)
        assert obs[24] == pytest.approx(2 * min(info["distance"], diagonal) / diagonal - 1, abs=1e-6)
        error = math.atan2(GOAL[1] - y, GOAL[0] - x) - theta
        assert obs[25] == pytest.approx(math.sin(error), abs=1e-6)
        assert obs[26] == pytest.approx(math.cos(error), abs=1e-6)
        lx, ly = info["local_goal"]
        cap = env.look_ahead
        assert obs[27] == pytest.approx(2 * min(math.hypot(lx - x, ly - y), cap) / cap - 1, abs=1e-6)
        bearing = math.atan2(ly - y, lx - x) - theta
        assert obs[28] == pytest.approx(math.sin(bearing), abs=1e-6)
        assert obs[29] == pytest.approx(math.cos(bearing), abs=1e-6)
        obs, _, terminated, truncated, info = env.step(int(rng.integers(8)))
        if terminated or truncated:
            obs, info = env.reset()


def test_local_goal_lies_on_a_shortest_path_in_free_space(env):
    inflated = collision.inflate(env.map, env.plan_radius)
    for trip in range(3):
        _, info = env.reset(options={"trip": trip})
        x, y, _ = info["pose"]
        here = env.map.world_to_cell(x, y)
        lx, ly = info["local_goal"]
        there = env.map.world_to_cell(lx, ly)
        assert not inflated.occupied[there]
        path = astar(inflated, here, there, connectivity=8)
        assert env.field[here] == pytest.approx(path[1] + env.field[there], abs=1e-9)
        assert env.field[here] - env.field[there] >= env.look_ahead - 1e-9


def test_held_out_trips_are_fixed_distinct_and_in_region_a(env):
    trips = env.held_out_trips
    assert trips.shape == (50, 3) and not trips.flags.writeable
    np.testing.assert_array_equal(trips, held_out_trips())
    x_low, x_high, y_low, y_high = START_REGION
    assert np.all((trips[:, 0] >= x_low) & (trips[:, 0] <= x_high))
    assert np.all((trips[:, 1] >= y_low) & (trips[:, 1] <= y_high))
    assert np.all(np.abs(trips[:, 2]) <= math.pi)
    cells = {env._cell_index(x, y) for x, y, _ in trips}
    assert len(cells) == 50
    assert not np.any(collision.disk_collides(env.map, trips[:, :2], env.plan_radius))
    # training draws never start from a held-out cell, and do cover the rest of the region
    env.reset(seed=0)
    drawn = {env._cell_index(*env.reset()[1]["pose"][:2]) for _ in range(300)}
    assert not drawn & cells and len(drawn) > 100


def test_verification_starts_and_options(env):
    assert len(VERIFICATION_STARTS) == 4
    for j, pose in enumerate(VERIFICATION_STARTS):
        _, info = env.reset(options={"verification": j})
        np.testing.assert_allclose(info["pose"], pose)
        assert not collision.disk_collides(env.map, pose[:2], env.plan_radius)
        assert 9.5 <= info["shortest_path"] <= 12.0
    _, info = env.reset(options={"trip": 7})
    np.testing.assert_allclose(info["pose"], env.held_out_trips[7])
    _, info = env.reset(options={"start": (5.0, 1.0, 0.0)})
    np.testing.assert_allclose(info["pose"], (5.0, 1.0, 0.0))
    with pytest.raises(ValueError, match=r"options\['trip'\] must be an integer in \[0, 50\)"):
        env.reset(options={"trip": 50})
    with pytest.raises(ValueError, match=r"options\['verification'\] must be an integer in \[0, 4\)"):
        env.reset(options={"verification": True})
    with pytest.raises(ValueError, match="goal is B"):
        env.reset(options={"goal": (1.0, 1.0)})
    with pytest.raises(ValueError, match="give one of"):
        env.reset(options={"trip": 0, "verification": 0})


def test_same_seed_same_starts():
    a, b = HospitalLobby(), HospitalLobby()
    for seed in range(5):
        np.testing.assert_array_equal(a.reset(seed=seed)[1]["pose"], b.reset(seed=seed)[1]["pose"])


def test_reward_telescopes_and_terminals_are_exact(env):
    obs, info = env.reset(options={"verification": 0})
    start = info["path_distance"]
    total = 0.0
    for _ in range(40):
        before = env.path_distance
        sin_b, cos_b = obs[28], obs[29]
        bearing = math.atan2(sin_b, cos_b)
        action = 0 if abs(bearing) < 0.2 else (2 if bearing > 0 else 3)
        obs, reward, terminated, _truncated, info = env.step(action)
        assert not terminated
        progress = before - info["path_distance"]
        heading = -0.01 * abs(math.atan2(obs[28], obs[29])) / math.pi
        assert reward == pytest.approx(heading + progress, abs=1e-6)
        total += progress
    assert total == pytest.approx(start - info["path_distance"])
    assert info["time_s"] == pytest.approx(40 * 0.25)
    # drive backwards into the bottom wall: exactly the collision reward
    env.reset(options={"start": (3.0, 0.6, math.pi / 2)})
    for _ in range(20):
        _, reward, terminated, _, info = env.step(1)
        if terminated:
            break
    assert info["collision"] and reward == -10.0
    assert 0.0 < info["path_length"] < 0.6
    # one step from B: exactly the goal reward
    env.reset(options={"start": (GOAL[0] - 0.3, GOAL[1], 0.0)})
    _, reward, terminated, _, info = env.step(0)
    assert terminated and info["is_success"] and reward == 10.0
    assert info["path_length"] == pytest.approx(0.05)


def test_render_draws_the_local_goal():
    env = HospitalLobby(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    assert np.any(np.all(frame == (240, 140, 30), axis=-1))


def test_following_the_local_goal_reaches_b(env):
    # turn towards the local goal (in place beyond 0.6 rad, left/right-front beyond 0.15 rad), else front
    for j in range(len(VERIFICATION_STARTS)):
        obs, info = env.reset(options={"verification": j})
        for _ in range(env.max_steps):
            bearing = math.atan2(obs[28], obs[29])
            if abs(bearing) < 0.15:
                action = 0
            elif abs(bearing) < 0.6:
                action = 4 if bearing > 0 else 5
            else:
                action = 2 if bearing > 0 else 3
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert info["is_success"] and not info["collision"]
        assert info["path_length"] <= info["shortest_path"]


def test_the_clearance_penalty_applies_when_asked():
    """NavReward's clearance term (off by default) is subtracted on every non-terminal step."""
    plain, penalised = HospitalLobby(), HospitalLobby(reward={"clearance": 0.5, "clearance_distance": 3.0})
    plain.reset(options={"verification": 0})
    penalised.reset(options={"verification": 0})
    charged = 0
    for action in (0, 0, 2, 0, 3):
        _, expected, terminated, _, _ = plain.step(action)
        _, reward, _, _, _ = penalised.step(action)
        assert not terminated
        penalty = 0.5 * max(0.0, 1.0 - float(penalised.ranges.min()) / 3.0)
        assert reward == pytest.approx(expected - penalty, abs=1e-12)
        charged += penalty > 0
    assert charged
