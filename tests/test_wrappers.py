"""NavWorld observation wrappers: hand-placed observations and poses land in the expected bins."""

from __future__ import annotations

import math
import pickle
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from rlnav_edu.agents.linear import LinearSarsa
from rlnav_edu.agents.tabular import Sarsa
from rlnav_edu.experiments import train
from rlnav_edu.features import TileCoder
from rlnav_edu.maps import parse_ascii_map
from rlnav_edu.worlds.nav import NavWorld
from rlnav_edu.worlds.wrappers import NavObservationReducer, QuantizedNavObservation, SectorNavObservation

# 2 m x 2 m box, one-cell (0.1 m) walls: the free interior is [0.1, 1.9]^2
BOX = parse_ascii_map("resolution: 0.1\n\n" + "\n".join(
    ["#" * 20] + ["#" + "." * 18 + "#" for _ in range(18)] + ["#" * 20]), name="box")

MIN_RANGE, MAX_RANGE = 0.12, 3.5  # the TurtleBot3-like default LiDAR


def scaled(ranges) -> np.ndarray:
    return 2.0 * (np.asarray(ranges, dtype=float) - MIN_RANGE) / (MAX_RANGE - MIN_RANGE) - 1.0


def raw_obs(env, ranges=None, distance=1.0, bearing=0.0) -> np.ndarray:
    """A NavWorld observation built by hand (ranges [m] per beam, distance [m], bearing [rad])."""
    n = env.unwrapped.lidar.n_beams
    ranges = np.full(n, MAX_RANGE) if ranges is None else np.asarray(ranges, dtype=float)
    cap = env.unwrapped.distance_cap
    return np.concatenate([scaled(ranges), [2 * distance / cap - 1, math.sin(bearing), math.cos(bearing)]])


@pytest.fixture
def quantized():
    return QuantizedNavObservation(NavWorld(BOX), n_sectors=4, range_edges=(0.3, 0.6), n_bearing_bins=8,
                                   distance_edges=(0.5, 1.5))


def test_sectors_split_the_24_beams_evenly_from_the_back_counter_clockwise(quantized):
    # beam i at -π + 2πi/24: beams 0-5 back-right, 6-11 front-right, 12-17 front-left, 18-23 back-left
    assert quantized.reducer.sector_of_beam.tolist() == [0] * 6 + [1] * 6 + [2] * 6 + [3] * 6
    assert quantized.observation_space.n == 3**4 * 8 * 3 == 1944
    front = NavObservationReducer(np.linspace(-math.pi / 2, math.pi / 2, 9), 0.1, 3.0, 5.0, n_sectors=3,
                                  fov=math.pi)
    assert front.sector_of_beam.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2]


def test_hand_placed_observations_map_to_expected_bins(quantized):
    env = quantized
    assert env.quantize(raw_obs(env)) == ((2, 2, 2, 2), 0, 1)
    ranges = np.full(24, MAX_RANGE)
    ranges[12] = 0.2   # straight ahead (angle 0) opens the front-left sector
    ranges[7] = 0.45   # front-right, between the edges
    ranges[23] = 0.6   # back-left, exactly on an edge: the farther bin
    assert env.quantize(raw_obs(env, ranges))[0] == (2, 1, 0, 2)
    for bearing, expected in ((0.0, 0), (math.pi / 2, 2), (-math.pi / 2, 6), (math.pi, 4),
                              (math.pi / 8 - 1e-3, 0), (math.pi / 8 + 1e-3, 1), (-math.pi / 8 + 1e-3, 0),
                              (-math.pi / 8 - 1e-3, 7), (-3.1, 4)):
        assert env.quantize(raw_obs(env, bearing=bearing))[1] == expected, bearing
    for distance, expected in ((0.2, 0), (0.5, 1), (1.49, 1), (1.51, 2), (2.5, 2)):
        assert env.quantize(raw_obs(env, distance=distance))[2] == expected, distance


def test_state_index_round_trip_and_mixed_radix(quantized):
    env = quantized
    states = {env.state_index(*env.decode(s)) for s in range(env.n_states)}
    assert states == set(range(env.n_states))
    # sector 0 most significant, the distance bin least significant
    assert env.state_index((0, 0, 0, 0), 0, 1) == 1
    assert env.state_index((0, 0, 0, 0), 1, 0) == 3
    assert env.state_index((0, 0, 0, 1), 0, 0) == 24
    assert env.state_index((1, 0, 0, 0), 0, 0) == 27 * 24
    assert env.observation(raw_obs(env, bearing=math.pi / 2)) == env.state_index((2, 2, 2, 2), 2, 1)


def test_a_real_pose_next_to_a_wall(quantized):
    """Robot at (1.0, 0.35) facing +x, wall 0.25 m below it, goal 1 m to its left."""
    options = {"start": (1.0, 0.35, 0.0), "goal": (1.0, 1.35)}
    state, info = quantized.reset(seed=0, options=options)
    np.testing.assert_allclose(info["pose"], [1.0, 0.35, 0.0])
    raw, _ = quantized.unwrapped.reset(seed=0, options=options)
    # below: beams at -105° (back-right) and -90° (front-right) hit the wall at ≈ 0.26 and 0.25 m;
    # the nearest walls on the left half are 0.9 m away (beam 0°) and 0.9 / cos 15° (beam 165°)
    minima, distance, bearing = quantized.reducer.reduce(raw)
    expected = [0.25 / math.sin(math.radians(105)), 0.25, 0.9, 0.9 / math.cos(math.radians(15))]
    np.testing.assert_allclose(minima, expected, atol=1e-5)
    assert distance == pytest.approx(1.0, abs=1e-5) and bearing == pytest.approx(math.pi / 2, abs=1e-6)
    assert quantized.quantize(raw) == ((0, 0, 2, 2), 2, 1)
    assert quantized.decode(state) == ((0, 0, 2, 2), 2, 1)


def test_sector_vector_values_by_hand():
    env = SectorNavObservation(NavWorld(BOX), n_sectors=4)
    assert env.observation_space.shape == (7,) and env.range_cap == 1.0
    obs, _ = env.reset(seed=0, options={"start": (1.0, 0.35, 0.0), "goal": (1.0, 1.35)})
    expected_minima = np.array([0.25 / math.sin(math.radians(105)), 0.25, 0.9, 0.9 / math.cos(
        math.radians(15))])
    np.testing.assert_allclose(obs[:4], 2 * (expected_minima - 0.12) / (1.0 - 0.12) - 1, atol=1e-5)
    cap = env.unwrapped.distance_cap
    np.testing.assert_allclose(obs[4:], [2 * 1.0 / cap - 1, 1.0, 0.0], atol=1e-5)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    far = env.observation(raw_obs(env, distance=100.0))
    assert far[:4].tolist() == [1.0] * 4 and far[4] == 1.0


def test_wrapped_worlds_pass_the_env_checker_and_pickle():
    for env in (QuantizedNavObservation(NavWorld(BOX)), SectorNavObservation(NavWorld(BOX))):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*different from the unwrapped.*")
            warnings.filterwarnings("ignore", message=".*not having a spec.*")
            check_env(env, skip_render_check=True)
        copy = pickle.loads(pickle.dumps(env))
        a, _ = env.reset(seed=3)
        b, _ = copy.reset(seed=3)
        np.testing.assert_array_equal(a, b)


def test_learners_run_on_both_wrappers():
    tabular_env = QuantizedNavObservation(NavWorld(BOX, max_steps=50))
    agent = Sarsa(tabular_env.observation_space.n, tabular_env.action_space.n, alpha=0.2, gamma=0.99,
                  epsilon=0.1, seed=0)
    frame = train(agent, tabular_env, 3, seed=0)
    assert len(frame) == 3 and np.count_nonzero(agent.Q) > 0
    linear_env = SectorNavObservation(NavWorld(BOX, max_steps=50))
    coder = TileCoder.from_space(linear_env.observation_space, n_tilings=8, tiles_per_dim=4, size=4096)
    linear = LinearSarsa(coder, linear_env.action_space.n, alpha=0.1 / 8, gamma=0.99, epsilon=0.1, seed=0)
    assert len(train(linear, linear_env, 3, seed=0)) == 3


def test_bad_arguments_and_inputs():
    world = NavWorld(BOX)
    with pytest.raises(ValueError, match=r"sector\(s\) .* hold no LiDAR beam \(24 beams\); use fewer"):
        QuantizedNavObservation(world, n_sectors=48)
    with pytest.raises(ValueError, match="range_edges must be positive, increasing"):
        QuantizedNavObservation(world, range_edges=(0.6, 0.3))
    with pytest.raises(ValueError, match="n_bearing_bins must be a positive integer"):
        QuantizedNavObservation(world, n_bearing_bins=0)
    with pytest.raises(ValueError, match="range_cap must be in"):
        SectorNavObservation(world, range_cap=10.0)
    with pytest.raises(TypeError, match="need a NavWorld"):
        import gymnasium as gym

        QuantizedNavObservation(gym.make("MountainCar-v0"))
    env = QuantizedNavObservation(world)
    with pytest.raises(ValueError, match=r"NavWorld observation of shape \(27,\), got shape \(26,\)"):
        env.quantize(np.zeros(26))


def test_any_observation_in_the_box_maps_into_the_spaces(quantized):
    sectors = SectorNavObservation(NavWorld(BOX))
    rng = np.random.default_rng(4)
    for _ in range(300):
        obs = rng.uniform(-1, 1, 27).astype(np.float32)
        obs[25:] = [math.sin(b := rng.uniform(-math.pi, math.pi)), math.cos(b)]
        sector_bins, bearing_bin, distance_bin = quantized.quantize(obs)
        assert all(0 <= s < 3 for s in sector_bins) and 0 <= bearing_bin < 8 and 0 <= distance_bin < 3
        state = quantized.observation(obs)
        assert quantized.observation_space.contains(state)
        assert quantized.decode(state) == (sector_bins, bearing_bin, distance_bin)
        assert sectors.observation_space.contains(sectors.observation(obs))


# ------------------------------------------------------------------ OneHotObservation
def test_one_hot_observation_on_the_ledge():
    import gymnasium as gym

    import rlnav_edu  # noqa: F401  (registers rlnav_edu/Grid-v0)
    from rlnav_edu.worlds.wrappers import OneHotObservation

    env = OneHotObservation(gym.make("rlnav_edu/Grid-v0", map="ledge", slip=0.1))
    assert env.observation_space.shape == (15,) and env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=3)
    assert obs.tolist() == [0.0] * 10 + [1.0] + [0.0] * 4  # the start cell, row 2 col 0
    obs, reward, terminated, _, _ = env.step(1)  # right: into the drop, unless the robot slips
    assert obs.sum() == 1.0 and obs.argmax() == env.unwrapped.s
    assert terminated == (obs.argmax() in (11, 12, 13)) and (reward == -100.0) == terminated
    assert env.observation_space.contains(obs)
    obs[:] = 0.0  # the wrapper hands out copies, not rows of its table
    assert env.observation(4).sum() == 1.0
    restored = pickle.loads(pickle.dumps(env))
    assert restored.reset(seed=3)[0].argmax() == 10
    with pytest.raises(TypeError, match="needs a Discrete observation space"):
        OneHotObservation(gym.make("CartPole-v1"))
