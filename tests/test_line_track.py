"""LineTrack-v0 (seed S3): exact track geometry, exact camera images, rewards, episode ends."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FrameStackObservation

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.worlds.line_track import LINE, LineTrackWorld, camera_grid, line_track_starts, render_camera
from rlnav_edu.worlds.tracks import TRACKS, make_track


def _place(env, s, direction=1, offset=0.0, heading_error=0.0):
    return env.reset(seed=0, options={"s": s, "direction": direction, "offset": offset,
                                      "heading_error": heading_error})


# ----------------------------------------------------------------------------- geometry


def test_oval_has_the_analytic_length_and_extent():
    track = make_track("oval")
    assert track.length == pytest.approx(2 * (3 - 1) + 2 * (2 - 1) + 2 * math.pi * 0.5, abs=1e-12)
    lo, hi = track.extent
    np.testing.assert_allclose(lo, [0, 0], atol=1e-12)
    np.testing.assert_allclose(hi, [3, 2], atol=1e-12)


@pytest.mark.parametrize("name", TRACKS)
def test_points_project_back_with_their_lateral_offset(name):
    track = make_track(name)
    rng = np.random.default_rng(0)
    for s in rng.uniform(0, track.length, 200):
        x, y, heading = track.point(s)
        e = rng.uniform(-0.12, 0.12)
        px, py = x - e * math.sin(heading), y + e * math.cos(heading)  # e to the left of the tangent
        s_back, e_back, _ = track.project(px, py)
        assert math.remainder(s_back - s, track.length) == pytest.approx(0.0, abs=1e-9)
        assert e_back == pytest.approx(e, abs=1e-9)


def test_arc_points_lie_on_their_circle():
    for seg in make_track("s-curves").segments:
        if seg.curvature == 0:
            continue
        cx, cy = seg.centre
        for t in np.linspace(0, seg.length, 7):
            x, y, _ = seg.point(t)
            assert math.hypot(x - cx, y - cy) == pytest.approx(seg.radius, abs=1e-12)


def test_s_curves_turn_both_ways_down_to_0_3_m_with_a_dashed_stretch():
    track = make_track("s-curves")
    curvatures = [seg.curvature for seg in track.segments]
    assert min(curvatures) < 0 < max(curvatures)
    assert min(seg.radius for seg in track.segments) == pytest.approx(0.3)
    dashed = [seg for seg in track.segments if seg.dashes is not None]
    assert dashed
    near, far, _ = LineTrackWorld().camera_patch
    assert all(seg.dashes[1] > far - near for seg in dashed)  # gaps longer than the camera patch


# ----------------------------------------------------------------------------- camera


def test_camera_on_the_line_centre_sees_the_middle_columns():
    env = LineTrackWorld()  # 48 x 64, 6.25 mm pixels: the 5 cm line is 8 columns
    image, info = _place(env, s=1.0)
    assert image.dtype == np.uint8 and image.shape == (48, 64)
    assert info["lateral_offset"] == pytest.approx(0.0, abs=1e-12)
    expected = np.zeros((48, 64), np.uint8)
    expected[:, 28:36] = LINE
    np.testing.assert_array_equal(image, expected)


@pytest.mark.parametrize("pixels", [-4, -2, 3, 8])
def test_offset_shifts_the_line_by_the_matching_pixels(pixels):
    env = LineTrackWorld()
    pixel = 0.4 / 64
    image, info = _place(env, s=1.2, offset=pixels * pixel)
    assert info["lateral_offset"] == pytest.approx(pixels * pixel, abs=1e-12)
    columns = np.flatnonzero(image.all(axis=0))
    # the robot is left of the line by the offset: the line moves right in the image
    np.testing.assert_array_equal(columns, np.arange(28, 36) + pixels)
    assert not image[:, ~np.isin(np.arange(64), columns)].any()


def test_driving_the_other_way_mirrors_nothing_on_a_straight():
    env = LineTrackWorld()
    forwards, _ = _place(env, s=1.0, direction=1)
    backwards, info = _place(env, s=1.0, direction=-1)
    np.testing.assert_array_equal(forwards, backwards)
    assert info["pose"][2] == pytest.approx(math.pi)


def test_off_the_track_no_line_pixels():
    env = LineTrackWorld()
    image, _ = env.reset(seed=0, options={"pose": (1.5, 1.0, 0.3)})  # the oval's middle
    assert not image.any()


def test_camera_on_an_arc_is_the_analytic_annulus():
    env = LineTrackWorld(image_shape=(30, 40))
    track = env.track
    arc = next(seg for seg in track.segments if seg.curvature != 0)
    x, y, heading = arc.point(0.3 * arc.length)
    pose = (x + 0.01, y - 0.02, heading + 0.2)
    image = render_camera(track, pose, env.forward, env.left, segments=range(len(track.segments)))
    cx, cy = arc.centre
    forward, left = camera_grid((30, 40), env.camera_patch)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    X = pose[0] + c * forward[:, None] - s * left[None, :]
    Y = pose[1] + s * forward[:, None] + c * left[None, :]
    on_ring = np.abs(np.hypot(X - cx, Y - cy) - arc.radius) <= 0.025
    angle = np.mod(np.arctan2(Y - cy, X - cx) - (arc.heading - 0.5 * math.pi), 2 * math.pi)
    expected = on_ring & (angle <= arc.length / arc.radius)
    assert expected.sum() > 50
    np.testing.assert_array_equal(image == LINE, expected)


def test_the_dashed_stretch_has_blank_frames_on_the_line():
    env = LineTrackWorld(track="s-curves")
    dashed = [seg for seg in env.track.segments if seg.dashes is not None]
    blank = 0
    for seg in dashed:
        for t in np.linspace(0, seg.length, 40):
            image, _ = _place(env, s=seg.s0 + t)
            blank += not image.any()
    assert blank > 0


def test_pixel_noise_is_seeded():
    env = LineTrackWorld(pixel_noise=20.0)
    a, _ = env.reset(seed=4)
    b, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.uint8 and 0 < np.count_nonzero(a) < a.size


# ----------------------------------------------------------------------------- rewards, ends


def test_rewards_follow_the_bands():
    env = LineTrackWorld()
    assert env.reward_for(0.0) == 1.0
    assert env.reward_for(-0.0125) == 1.0
    assert env.reward_for(0.02) == 0.5
    assert env.reward_for(-0.05) == 0.5
    assert env.reward_for(0.06) == -1.0
    assert env.reward_for(0.15) == -1.0
    assert env.reward_for(-0.1501) == -10.0
    assert LineTrackWorld(fall_penalty=-1.0).reward_for(0.2) == -1.0


def test_leaving_the_line_terminates_with_the_fall_penalty():
    env = LineTrackWorld(fall_penalty=-7.0)
    _place(env, s=1.0, offset=0.14, heading_error=0.0)
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(0)  # keep turning left, away from the line
        if terminated:
            break
    assert terminated and not truncated and reward == -7.0 and info["collision"] and not info["is_success"]


def proportional(env, info):
    """Proportional control on the true lateral offset and heading error to the line."""
    theta = env.pose[2]
    heading = env.track.point(info["s"])[2] + (0.0 if env.direction == 1 else math.pi)
    offset = info["lateral_offset"] * env.direction  # left of the direction of travel
    error = math.remainder(theta - heading, 2 * math.pi)
    u = -8.0 * offset - 1.0 * error
    return 0 if u > 0.12 else 1 if u < -0.12 else 2


@pytest.mark.parametrize("track", TRACKS)
def test_a_proportional_controller_laps_from_every_evaluation_start(track):
    env = LineTrackWorld(track=track)
    for start in line_track_starts(20, seed=5_001, track=track):
        _, info = env.reset(seed=0, options=start)
        for _ in range(env.max_steps):
            _, _, terminated, truncated, info = env.step(proportional(env, info))
            if terminated or truncated:
                break
        assert info["is_success"] and truncated and not terminated, (start, info)
        assert info["progress"] == pytest.approx(env.track.length, abs=0.11)


def test_lap_progress_counts_the_way_driven():
    env = LineTrackWorld()
    _, info = _place(env, s=2.0, direction=-1)
    for _ in range(5):
        _, _, _, _, info = env.step(2)
    assert info["progress"] == pytest.approx(0.25, abs=1e-9)  # 5 steps of 5 cm
    assert info["s"] == pytest.approx(1.75, abs=1e-9)


def test_starts_are_spread_both_ways_and_fixed():
    starts = line_track_starts(6, seed=1, track="oval")
    assert [s["direction"] for s in starts] == [1, -1, 1, -1, 1, -1]
    assert starts == line_track_starts(6, seed=1, track="oval")
    assert starts != line_track_starts(6, seed=2, track="oval")
    assert all(0 <= s["s"] < make_track("oval").length for s in starts)


# ----------------------------------------------------------------------------- gymnasium


def test_registered_with_the_contract():
    env = gym.make("rlnav_edu/LineTrack-v0")
    assert env.action_space == gym.spaces.Discrete(4)
    assert env.observation_space == gym.spaces.Box(0, 255, (48, 64), np.uint8)
    obs, info = env.reset(seed=0)
    assert obs.shape == (48, 64) and obs.dtype == np.uint8
    assert {"pose", "lateral_offset", "progress", "is_success"} <= set(info)
    small = gym.make("rlnav_edu/LineTrack-v0", track="s-curves", image_shape=(24, 32), fall_penalty=-1.0)
    assert small.observation_space.shape == (24, 32) and small.unwrapped.fall_penalty == -1.0


def test_frame_stacked_form_passes_check_env():
    env = FrameStackObservation(LineTrackWorld(image_shape=(24, 32)), 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # checking the wrapper is the point
        warnings.filterwarnings("ignore", message=".*different from the unwrapped")
        check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4, 24, 32) and obs.dtype == np.uint8
    assert all(np.array_equal(obs[0], obs[k]) for k in range(4))  # padded with the first frame


def test_rgb_render_shows_the_track_and_the_robot():
    env = LineTrackWorld(track="s-curves", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(2)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame == 255).all(axis=2).sum() > 1000  # the line
    assert ((frame[:, :, 0] == 220) & (frame[:, :, 1] == 60)).sum() > 20  # the robot disk


def test_bad_arguments_say_what():
    with pytest.raises(ValueError, match="track"):
        LineTrackWorld(track="figure-eight")
    with pytest.raises(ValueError, match="image_shape"):
        LineTrackWorld(image_shape=(0, 4))
    with pytest.raises(ValueError, match="camera_patch"):
        LineTrackWorld(camera_patch=(0.3, 0.1, 0.4))
    with pytest.raises(ValueError, match="unknown options"):
        LineTrackWorld().reset(options={"speed": 1})
    with pytest.raises(ValueError, match="direction"):
        LineTrackWorld().reset(options={"direction": 2})
    with pytest.raises(ValueError, match="action"):
        env = LineTrackWorld()
        env.reset(seed=0)
        env.step(4)
