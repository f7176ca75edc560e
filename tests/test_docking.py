"""DockingWorld (seed S2): tag observation on hand-placed poses, carried-forward estimate,
exact LiDAR and collisions, success, the scripted controller."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.kinematics import diff_drive_euler, diff_drive_exact
from rlnav_edu.worlds.docking import (
    DOCKING_ACTIONS,
    N_TAG,
    DockingController,
    DockingReward,
    DockingWorld,
    docking_trials,
    tag_in_robot_frame,
)

TAG = (1.5, 3.0)  # the tag of the default 3 m arena, normal pointing down (-y)


def make(**kwargs) -> DockingWorld:
    return DockingWorld(obstacle_prob=0.0, **kwargs)


def place(env: DockingWorld, start, box=None):
    return env.reset(seed=0, options={"start": start, "box": box})


def test_tag_in_view_straight_ahead():
    env = make()
    obs, info = place(env, (1.5, 1.0, math.pi / 2))  # 2 m below the tag, facing it
    assert info["visible"] and obs[0] == 1.0
    # distance 2 m of the 3 m cap, bearing 0, tag normal (-y) at ψ = -π/2 - π/2 = -π -> π
    np.testing.assert_allclose(obs[1], 2 * 2.0 / 3.0 - 1, atol=1e-7)
    np.testing.assert_allclose(obs[2:4], [0.0, 1.0], atol=1e-7)
    np.testing.assert_allclose(obs[4:6], [0.0, -1.0], atol=1e-7)
    # docking point 1.7 m straight ahead, heading error 0
    np.testing.assert_allclose(obs[6:8], [1.7 / 3.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(obs[8], 2 * 1.7 / 3.0 - 1, atol=1e-7)
    assert abs(obs[9]) < 1e-7


def test_tag_in_view_off_axis_hand_computed():
    env = make()
    # robot at (1.0, 1.5) facing 60°: tag offset (0.5, 1.5), heading 60°
    theta = math.radians(60)
    obs, info = place(env, (1.0, 1.5, theta))
    c, s = math.cos(theta), math.sin(theta)
    x_t, y_t = c * 0.5 + s * 1.5, -s * 0.5 + c * 1.5
    bearing = math.atan2(y_t, x_t)
    assert abs(math.degrees(bearing)) < 35  # inside the 70° field of view
    assert info["visible"]
    psi = -math.pi / 2 - theta
    np.testing.assert_allclose(obs[1], 2 * math.hypot(0.5, 1.5) / 3 - 1, atol=1e-6)
    np.testing.assert_allclose(obs[2:4], [math.sin(bearing), math.cos(bearing)], atol=1e-6)
    np.testing.assert_allclose(obs[4:6], [math.sin(psi), math.cos(psi)], atol=1e-6)
    # docking point (1.5, 2.7): offset (0.5, 1.2) rotated into the robot frame
    x_d, y_d = c * 0.5 + s * 1.2, -s * 0.5 + c * 1.2
    np.testing.assert_allclose(obs[6:8], [x_d / 3, y_d / 3], atol=1e-6)
    error = math.pi / 2 - theta
    np.testing.assert_allclose(obs[9], error / math.pi, atol=1e-6)
    assert tag_in_robot_frame((1.0, 1.5, theta), TAG, -math.pi / 2) == pytest.approx((x_t, y_t, psi))


def test_tag_outside_field_of_view():
    env = make()
    # bearing to the tag = 90° - θ; θ = 90° - 36° puts it 36° off the axis: out of the 35° half-FOV
    _, info = place(env, (1.5, 1.0, math.radians(54)))
    assert not info["visible"]
    _, info = place(env, (1.5, 1.0, math.radians(56)))
    assert info["visible"]
    assert not env.sees_tag((1.5, 1.0, math.radians(54)))


def test_tag_out_of_range():
    env = make(camera_range=2.0)
    assert env.sees_tag((1.5, 1.01, math.pi / 2))  # 1.99 m
    assert not env.sees_tag((1.5, 0.99, math.pi / 2))  # 2.01 m
    env = make()
    obs, info = place(env, (0.15, 0.15, math.atan2(2.85, 1.35)))  # 3.15 m, facing the tag
    assert not info["visible"] and obs[0] == 0.0


def test_tag_behind_the_robot():
    env = make()
    obs, info = place(env, (1.5, 1.0, -math.pi / 2))  # facing away from the tag
    assert not info["visible"] and obs[0] == 0.0
    assert not env.sees_tag((1.5, 1.0, -math.pi / 2))
    # the start sighting was never made, but the estimate is the true pose at reset
    np.testing.assert_allclose(obs[2:4], [math.sin(math.pi), math.cos(math.pi)], atol=1e-6)


@pytest.mark.parametrize("actions", [[3, 3, 3, 3, 3, 3, 1, 1, 0, 5, 4], [4, 4, 4, 4, 4, 4, 0, 0, 3, 2]])
def test_carried_forward_estimate_is_the_true_pose(actions):
    env = make()
    place(env, (1.2, 1.0, math.pi / 2))
    hidden = 0
    for a in actions:
        obs, _, terminated, _, info = env.step(a)
        assert not terminated
        hidden += not info["visible"]
        x_t, y_t, psi = tag_in_robot_frame(info["pose"], TAG, -math.pi / 2)
        np.testing.assert_allclose(env.estimate, (x_t, y_t, psi), atol=1e-12)
        np.testing.assert_allclose(obs[1], 2 * math.hypot(x_t, y_t) / 3 - 1, atol=1e-6)
    assert hidden >= 3, "the motion should take the tag out of view"


def test_euler_odometry_drifts_by_the_euler_step():
    env = make(odometry="euler")
    start = np.array([1.5, 1.0, math.pi / 2])
    place(env, tuple(start))
    info = {"visible": True}
    while info["visible"]:  # rotate right (exact for Euler too: v = 0) until the tag is out of view
        _, _, _, _, info = env.step(4)
    np.testing.assert_allclose(env.estimate, tag_in_robot_frame(info["pose"], TAG, -math.pi / 2), atol=1e-12)
    before = env.estimate
    pose_before = info["pose"]
    _, _, _, _, info = env.step(2)  # forward-right, out of view: Euler moves along the old heading
    assert not info["visible"]
    v, w = DOCKING_ACTIONS[2]
    dx, dy, _ = diff_drive_euler((0.0, 0.0, 0.0), v, w, env.dt)
    dtheta = w * env.dt
    px, py = before[0] - dx, before[1] - dy
    expected = (math.cos(dtheta) * px + math.sin(dtheta) * py, -math.sin(dtheta) * px + math.cos(dtheta) * py)
    np.testing.assert_allclose(env.estimate[:2], expected, atol=1e-12)
    truth = tag_in_robot_frame(info["pose"], TAG, -math.pi / 2)
    np.testing.assert_allclose(info["pose"], diff_drive_exact(pose_before, v, w, env.dt), atol=1e-12)
    error = math.hypot(env.estimate[0] - truth[0], env.estimate[1] - truth[1])
    assert 1e-4 < error < abs(v * w) * env.dt**2  # first-order drift, about v ω Δt² / 2


def test_lidar_exact_in_the_empty_arena_and_against_the_box():
    env = make(n_beams=4)  # beams at -π, -π/2, 0, π/2 (beam 0 backwards)
    place(env, (1.0, 0.5, 0.0))
    np.testing.assert_allclose(env.ranges, [1.0, 0.5, 1.5, 1.5])  # back, right, front (capped), left
    env = make(n_beams=4, lidar_range=3.5)
    place(env, (1.0, 0.5, 0.0))
    np.testing.assert_allclose(env.ranges, [1.0, 0.5, 2.0, 2.5], atol=1e-12)
    place(env, (1.5, 1.0, math.pi / 2), box=(1.5, 2.0))  # box face at y = 1.85: 0.85 m ahead
    # at θ = π/2: beam -π points -y (1.0 m), -π/2 points +x (1.5 m), 0 points +y (box), π/2 points -x
    np.testing.assert_allclose(env.ranges, [1.0, 1.5, 0.85, 1.5], atol=1e-12)
    place(env, (1.2, 1.0, math.pi / 2), box=(1.5, 2.0))  # x = 1.2 misses the box (1.35..1.65)
    np.testing.assert_allclose(env.ranges, [1.0, 1.8, 2.0, 1.2], atol=1e-12)


def test_lidar_matches_a_fine_ray_march_with_the_box():
    env = DockingWorld(obstacle_prob=1.0, lidar_range=3.5)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    march = np.arange(0.0, 3.5, 1e-4)
    for _ in range(20):
        env.reset()
        pose = env.pose + np.array([0.0, 0.0, rng.uniform(-1, 1)])
        expected = []
        for angle in env.angles:
            xs = pose[0] + march * math.cos(pose[2] + angle)
            ys = pose[1] + march * math.sin(pose[2] + angle)
            inside = (xs > 0) & (xs < 3) & (ys > 0) & (ys < 3)
            bx, by = env.box
            inside &= ~((np.abs(xs - bx) < 0.15) & (np.abs(ys - by) < 0.15))
            first = np.argmin(inside) if not inside.all() else len(march)
            expected.append(march[first] if first < len(march) else 3.5)
        np.testing.assert_allclose(env.scan(pose), np.clip(expected, 0.12, 3.5), atol=1.5e-4)


def test_collision_with_wall_and_box_stops_at_last_free_pose():
    env = make()
    place(env, (1.5, 2.85, math.pi / 2))  # 0.05 m to go before the disk touches the wall
    _, reward, terminated, _, info = env.step(0)  # 0.0375 m: free
    assert not terminated
    _, reward, terminated, _, info = env.step(0)
    assert terminated and info["collision"] and not info["is_success"] and reward == -10.0
    assert info["pose"][1] < 2.9 and info["pose"][1] > 2.85
    env = make()
    place(env, (1.5, 1.6, math.pi / 2), box=(1.5, 1.9))  # box bottom 1.75, disk top 1.7
    for _ in range(2):
        _, _, terminated, _, info = env.step(0)
    assert terminated and info["collision"]
    assert env.clearance(*info["pose"][:2]) > 0


def test_success_needs_position_and_heading():
    env = make()
    place(env, (1.5, 2.55, math.pi / 2 + math.radians(10)))
    for _ in range(3):  # 0.1125 m forward on a slight angle: within 0.1 m and 15°
        _, reward, terminated, _, info = env.step(0)
        if terminated:
            break
    assert info["is_success"] and reward == 10.0
    env = make()
    place(env, (1.5, 2.7, math.pi / 2 + math.radians(20)))  # at the point, 20° off
    _, _, terminated, _, info = env.step(5)  # reverse 2.5 cm, still 20° off
    assert not terminated and not info["is_success"] and info["distance"] < 0.1
    _, _, terminated, _, info = env.step(4)  # rotate right 8.6°: 11.4° off
    assert terminated and info["is_success"]


def test_no_reward_for_waiting_and_loops_do_not_pay():
    env = make()
    place(env, (1.0, 1.0, 0.0))
    rewards = []
    for a in (3, 4, 3, 4):  # left, right, left, right: back where it started
        rewards.append(env.step(a)[1])
    assert sum(rewards) == pytest.approx(-4 * env.reward_config.step)
    gamma = 0.99
    assert sum(gamma**k * r for k, r in enumerate(rewards)) < 0


def test_truncation_after_max_steps():
    env = make(max_steps=5)
    place(env, (1.0, 1.0, 0.0))
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(3)
    assert truncated and not terminated and not info["is_success"]


def test_box_on_the_approach_in_about_half_of_the_episodes():
    env = DockingWorld()
    env.reset(seed=1)
    boxes = []
    for _ in range(400):
        obs, info = env.reset()
        boxes.append(info["box"] is not None)
        assert info["visible"] and not info["collision"]
        if info["box"] is not None:
            bx, by = info["box"]
            assert abs(bx - 1.5) <= 0.2 and 1.6 <= by <= 2.1
            assert info["pose"][1] <= by - 0.35
        assert env.observation_space.contains(obs)
    assert 0.42 < np.mean(boxes) < 0.58


def test_curriculum_start_distance():
    env = DockingWorld(start_distance=(0.3, 0.6))
    env.reset(seed=2)
    for _ in range(50):
        _, info = env.reset()
        assert 0.3 <= info["distance"] <= 0.6 and info["box"] is None


def test_trials_are_fixed_and_balanced():
    a, b = docking_trials(20, seed=5), docking_trials(20, seed=5)
    assert a == b
    assert sum(t["box"] is not None for t in a) == 10
    assert docking_trials(20, seed=6) != a


def test_scripted_controller_docks_in_every_obstacle_free_trial():
    env = make()
    controller = DockingController()
    trials = docking_trials(60, seed=11, obstacle_prob=0.0)
    for k, trial in enumerate(trials):
        obs, info = env.reset(seed=k, options=trial)
        controller.reset()
        for _ in range(env.max_steps):
            obs, _, terminated, truncated, info = env.step(controller(obs))
            if terminated or truncated:
                break
        assert info["is_success"], f"trial {k} {trial}: stopped at {info['pose']}"


def test_registered_preset_and_errors():
    env = gym.make("rlnav_edu/Docking-v0")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (N_TAG + 24,) and env.spec.max_episode_steps == 200
    frame = gym.make("rlnav_edu/Docking-v0", render_mode="rgb_array")
    frame.reset(seed=0)
    assert frame.render().dtype == np.uint8
    with pytest.raises(ValueError, match="odometry"):
        DockingWorld(odometry="rk4")
    with pytest.raises(ValueError, match="collides"):
        make().reset(options={"start": (0.05, 1.0, 0.0)})
    env = make()
    place(env, (1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="outside"):
        env.step(6)
    with pytest.raises(ValueError, match="heading_radius"):
        DockingReward(heading_radius=0.0)


def test_non_positive_sizes_are_named_with_their_unit():
    message = r"DockingWorld: camera_fov must be a positive number of rad, got -1\.0"
    with pytest.raises(ValueError, match=message):
        DockingWorld(camera_fov=-1)
