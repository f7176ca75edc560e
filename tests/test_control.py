"""Path smoothing, pure pursuit with discrete commands, and the A* follower (seed S0's baseline)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rlnav_edu import collision
from rlnav_edu.control import AStarFollower, PurePursuit
from rlnav_edu.maps import OccupancyMap
from rlnav_edu.planning import astar, segment_free, smooth_path
from rlnav_edu.worlds.hospital import GOAL, VERIFICATION_STARTS, HospitalLobby
from rlnav_edu.worlds.nav import ACTION_SETS

S0 = ACTION_SETS["s0"]


@pytest.fixture(scope="module")
def env():
    return HospitalLobby()


def corridor() -> OccupancyMap:
    occupied = np.ones((12, 60), dtype=bool)
    occupied[2:10, 2:58] = False  # a straight corridor 0.4 m wide, 2.8 m long
    return OccupancyMap(occupied, resolution=0.05)


def test_a_straight_corridor_smooths_to_two_waypoints():
    grid = corridor()
    inflated = collision.inflate(grid, 0.1)
    path, _ = astar(inflated, (5, 5), (6, 54), connectivity=8)
    waypoints = smooth_path(grid, path, 0.1)
    assert waypoints.shape == (2, 2)
    np.testing.assert_allclose(waypoints[0], grid.cell_to_world(5, 5))
    np.testing.assert_allclose(waypoints[1], grid.cell_to_world(6, 54))


def test_smoothed_lobby_path_is_free_and_no_longer(env):
    inflated = collision.inflate(env.map, env.plan_radius)
    start = env.map.world_to_cell(*VERIFICATION_STARTS[0][:2])
    cells, length = astar(inflated, start, env.map.world_to_cell(*GOAL), connectivity=8)
    waypoints = smooth_path(env.map, cells, env.plan_radius)
    assert 2 < len(waypoints) < 12  # the route bends: a few segments, far fewer than cells
    smoothed = float(np.sum(np.hypot(*np.diff(waypoints, axis=0).T)))
    assert smoothed <= length + 1e-9
    assert smoothed >= math.dist(waypoints[0], waypoints[-1])
    for a, b in itertools.pairwise(waypoints):
        assert segment_free(env.map, a, b, env.plan_radius)
        # dense check of the footprint along the segment, independent of sweep_arc
        points = np.linspace(a, b, 400)
        assert not np.any(collision.disk_collides(env.map, points, env.radius))


def test_segment_free_by_geometry():
    grid = corridor()
    y = float(grid.cell_to_world(5, 0)[1])
    assert segment_free(grid, (0.3, 0.3), (2.5, 0.3), 0.15)
    assert not segment_free(grid, (0.3, 0.3), (2.5, 0.3), 0.21)  # the corridor is 0.4 m wide
    assert not segment_free(grid, (0.3, y), (0.3, 0.75), 0.05)  # into the top wall
    with pytest.raises(ValueError, match="inflate must be a radius > 0"):
        smooth_path(grid, [(5, 5)], 0.0)


def test_pure_pursuit_curvature_is_coulters():
    pursuit = PurePursuit(S0, look_ahead=0.5)
    pursuit.reset([(0.0, 0.0), (10.0, 0.0)])
    kappa, alpha = pursuit.curvature((0.0, -0.3, 0.0))
    # look-ahead point (0.5, 0): α = atan2(0.3, 0.5), L_d = hypot(0.5, 0.3)
    assert alpha == pytest.approx(math.atan2(0.3, 0.5))
    assert kappa == pytest.approx(2 * math.sin(alpha) / math.hypot(0.5, 0.3))
    assert kappa == pytest.approx(2 * 0.3 / (0.5**2 + 0.3**2))  # = 2 e / L_d^2


def test_choice_rule():
    pursuit = PurePursuit(S0, look_ahead=0.5)
    pursuit.reset([(0.0, 0.0), (10.0, 0.0)])
    assert pursuit((0.0, 0.0, 0.0)) == 0  # on the path, heading along it: front
    assert pursuit((0.0, 0.0, math.pi / 2)) == 3  # the path is to the right: turn right in place
    assert pursuit((0.0, 0.0, -math.pi)) in (2, 3)
    pursuit.reset([(0.0, 0.0), (10.0, 0.0)])
    assert pursuit((0.0, 0.0, -0.6)) == 4  # 34° to the left of the heading: left-front


def test_error_feedback_tracks_the_desired_turn_rate():
    pursuit = PurePursuit(S0, look_ahead=0.5)
    pursuit.reset([(0.0, 0.0), (10.0, 0.0)])
    pose = (0.0, -0.1, 0.0)
    kappa, _ = pursuit.curvature(pose)
    desired = 0.2 * kappa  # between 0 and 0.8 rad/s: no single command gives it
    assert 0.1 < desired < 0.7
    chosen = [S0[pursuit(pose)][1] for _ in range(200)]
    assert set(chosen) == {0.0, 0.8}
    assert np.mean(chosen) == pytest.approx(desired, abs=0.8 / 200 + 1e-9)


def test_bad_commands_and_paths():
    with pytest.raises(ValueError, match="no command drives forward"):
        PurePursuit([(0.0, 1.0), (-0.2, 0.0)])
    with pytest.raises(ValueError, match=r"path must be a \(k >= 1, 2\) array"):
        PurePursuit(S0).reset(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="look_ahead must be a positive"):
        PurePursuit(S0, look_ahead=0.0)


def drive(env, follower, options):
    _obs, info = env.reset(options=options)
    follower.reset(info)
    while True:
        _obs, _reward, terminated, truncated, info = env.step(follower(info))
        if terminated or truncated:
            return info


@pytest.fixture(scope="module")
def follower(env):
    return AStarFollower(env.map, env.radius, env.commands, margin=0.1, look_ahead=0.5, dt=env.dt)


def test_astar_follower_reaches_b_from_every_verification_start(env, follower):
    for j in range(len(VERIFICATION_STARTS)):
        info = drive(env, follower, {"verification": j})
        assert info["is_success"] and not info["collision"]
        # near the shortest path: the grid field's 8-connected length is an upper bound of the
        # Euclidean shortest path, and the trip is never shorter than the straight line
        assert math.dist(VERIFICATION_STARTS[j][:2], GOAL) <= info["path_length"] + 0.3
        assert info["path_length"] <= 1.02 * info["shortest_path"]


def test_astar_follower_on_the_held_out_trips(env, follower):
    lengths = []
    for i in range(len(env.held_out_trips)):
        info = drive(env, follower, {"trip": i})
        assert info["is_success"] and not info["collision"], f"trip {i}"
        lengths.append(info["path_length"] / info["shortest_path"])
    assert max(lengths) <= 1.02


def test_astar_follower_starts_next_to_a_wall(env, follower):
    # (3.0, 0.3): the disk fits but the planner's inflated grid blocks the cell; the plan snaps
    info = drive(env, follower, {"start": (3.0, 0.3, 0.0)})
    assert info["is_success"] and not info["collision"]


def test_predicted_pose_is_the_pose_after_the_pending_commands_and_rescues_a_delayed_operator():
    from rlnav_edu.control import PredictedPose
    from rlnav_edu.worlds.hospital import VERIFICATION_STARTS, HospitalLobby
    from rlnav_edu.worlds.wrappers import DelayedAction

    world = HospitalLobby()
    predictor = PredictedPose(None, world.commands, world.dt)
    start = np.array(VERIFICATION_STARTS[0])
    pending = (0, 4, 4, 2)
    world.reset(seed=0, options={"start": start})
    for action in pending:  # free space around the start: the world moves exactly as predicted
        _, _, terminated, _, info = world.step(action)
        assert not terminated
    np.testing.assert_allclose(predictor.predict(start, pending), info["pose"], atol=1e-12)
    np.testing.assert_array_equal(predictor.predict(start, ()), start)
    # a 4-step delay: the plain operator's steering is late; the predicted one reaches B every time
    outcomes = {}
    for name in ("plain", "predicted"):
        env = DelayedAction(HospitalLobby(), 4)
        follower = AStarFollower(env.unwrapped.map, env.unwrapped.radius, env.unwrapped.commands)
        operator = follower if name == "plain" else PredictedPose(follower, env.unwrapped.commands, 0.25)
        reached = 0
        for j in range(len(VERIFICATION_STARTS)):
            _, info = env.reset(seed=j, options={"verification": j})
            operator.reset(info)
            while True:
                _, _, terminated, truncated, info = env.step(operator(info))
                if terminated or truncated:
                    break
            reached += info["is_success"]
        outcomes[name] = reached
    assert outcomes["predicted"] == len(VERIFICATION_STARTS)
    with pytest.raises(ValueError, match="dt must be a positive number of s"):
        PredictedPose(None, world.commands, 0.0)


def test_astar_follower_plans_again_when_driven_off_its_path(env):
    follower = AStarFollower(env.map, env.radius, env.commands, dt=env.dt, replan_distance=0.3)
    _, info = env.reset(options={"verification": 0})
    follower.reset(info)
    for action in [2] * 6 + [0] * 15:  # someone else drives: a turn, then 0.75 m off the plan
        _, _, terminated, _, info = env.step(action)
        assert not terminated
    assert follower.replans == 0
    while True:
        _, _, terminated, truncated, info = env.step(follower(info))
        if terminated or truncated:
            break
    assert info["is_success"] and follower.replans >= 1
    # never: the default follows the first plan for ever
    assert AStarFollower(env.map, env.radius, env.commands).replan_distance == math.inf
    with pytest.raises(ValueError, match="replan_distance"):
        AStarFollower(env.map, env.radius, env.commands, replan_distance=0.0)


class RammingPolicy:
    """Scores 'front' highest, always."""

    def __init__(self, n):
        self.scores = np.zeros(n)
        self.scores[0] = 1.0


def test_safety_shield_vetoes_the_command_into_a_wall_and_never_collides(env):
    from rlnav_edu.control import SafetyShield

    shield = SafetyShield(env, horizon=2, margin=0.03)
    scores = RammingPolicy(len(env.commands)).scores
    # facing the bottom wall from 0.5 m: 'front' is safe until the disk gets within the margin
    _, info = env.reset(options={"start": (3.0, 0.55, -math.pi / 2)})
    chosen = []
    for _ in range(60):
        action = shield.choose(scores, info["pose"])
        chosen.append(action)
        _, _, terminated, _, info = env.step(action)
        assert not info["collision"]
        assert not terminated
    assert chosen[0] == 0 and set(chosen) != {0}  # it drove, then was kept off the wall
    # at the wall: sweeping 'front' for 2 steps with r + margin would touch it
    env.reset(options={"start": (3.0, 0.05 + env.radius + 0.04, -math.pi / 2)})
    pose = np.array(env.pose)
    mask = shield.safe(pose)
    assert not mask[0] and mask[2] and mask[3]  # turns on the spot stay safe
    _, collided, _ = collision.sweep_arc(env.map, pose, *env.commands[0], 2 * env.dt, env.radius + 0.03,
                                         motion=env.motion(0))
    assert collided
    # an operator's command: kept when safe, else bent to the nearest allowed twist
    assert shield.filter(2, pose) == 2 and shield(3, {"pose": pose}) == 3
    bent = shield.filter(0, pose)
    assert bent != 0 and mask[bent]
    with pytest.raises(ValueError, match="outside the 8 commands"):
        shield.filter(8, pose)
    # far from everything every command is safe without a sweep
    assert shield.safe((6.0, 4.0, 0.0)).all() or not collision.clearance_lower_bound(
        env.map, 6.0, 4.0, shield._far) >= shield._far


def test_safety_shield_rejects_bad_arguments(env):
    from rlnav_edu.control import SafetyShield

    with pytest.raises(ValueError, match="horizon"):
        SafetyShield(env, horizon=0)
    with pytest.raises(ValueError, match="margin"):
        SafetyShield(env, margin=-0.1)
    with pytest.raises(TypeError, match="NavWorld-like"):
        SafetyShield(object())
    with pytest.raises(ValueError, match="3 scores for 8 commands"):
        SafetyShield(env).choose(np.zeros(3), (6.0, 4.0, 0.0))


def _follow(env, follower, options, seed):
    _, info = env.reset(seed=seed, options=options)
    follower.reset(info)
    while True:
        _, _, terminated, truncated, info = env.step(follower(info))
        if terminated or truncated:
            return info


def test_local_goal_follower_drives_the_greenhouse_held_out_pairs_without_a_collision():
    from rlnav_edu.control import LocalGoalFollower
    from rlnav_edu.worlds.greenhouse import Greenhouse

    env = Greenhouse()
    follower = LocalGoalFollower(env)
    assert follower.shield is not None and follower.pursuit.commands == env.commands
    for k, pair in enumerate(env.eval_pairs[:25]):
        info = _follow(env, follower, {"start": pair[:3], "goal": pair[3:]}, k)
        assert info["is_success"] and not info["collision"], k
    # unshielded, pure pursuit of the local goal clips the plants in the 0.23 m aisles
    bare = LocalGoalFollower(env, shield=False)
    outcomes = [_follow(env, bare, {"start": p[:3], "goal": p[3:]}, k)["collision"]
                for k, p in enumerate(env.eval_pairs[:25])]
    assert any(outcomes)


def test_local_goal_follower_takes_over_anywhere_in_the_lobby(env):
    from rlnav_edu.control import LocalGoalFollower

    follower = LocalGoalFollower(env)
    for j, start in enumerate(VERIFICATION_STARTS):
        info = _follow(env, follower, {"start": start}, j)
        assert info["is_success"] and not info["collision"], j
