"""FrameStackReplay (each frame stored once) and DQN on stacked uint8 frames (seed S3)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from gymnasium.wrappers import FrameStackObservation

from rlnav_edu.agents.dqn import DQN
from rlnav_edu.replay import FrameStackReplay, ReplayBuffer
from rlnav_edu.worlds.line_track import LineTrackWorld

NET = {"type": "image", "in_shape": [4, 12, 16], "n_actions": 4, "channels": [4, 8], "kernels": [4, 3],
       "strides": [2, 1], "hidden": 16, "dueling": True}


def _rollout(env, steps, seed):
    """(obs, action, reward, next_obs, terminated, truncated) of random steps, episodes restarted."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(steps):
        action = int(rng.integers(4))
        next_obs, reward, terminated, truncated, _ = env.step(action)
        out.append((obs, action, reward, next_obs, terminated, truncated))
        obs = env.reset()[0] if terminated or truncated else next_obs
    return out


def _same_samples(frames, plain, draws=5, batch=64):
    for k in range(draws):
        a, b = frames.sample(batch, np.random.default_rng(k)), plain.sample(batch, np.random.default_rng(k))
        for key in ("obs", "actions", "rewards", "next_obs", "terminated"):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("frames", [4, 1])
def test_samples_equal_a_plain_buffer_fed_the_same_steps(frames):
    env = FrameStackObservation(LineTrackWorld(image_shape=(12, 16), pixel_noise=30.0), frames)
    steps = _rollout(env, 700, seed=0)
    shape = (frames, 12, 16)
    stored, plain = FrameStackReplay(300, shape), ReplayBuffer(300, shape, obs_dtype=np.uint8)
    for step in steps:
        stored.add(*step)
        plain.add(*step)
    assert len(stored) == len(plain) == 300
    _same_samples(stored, plain)
    # each step stored about one new frame (not 2k): the frame counter says so
    assert stored.n_frames < 700 + frames * 80


@pytest.mark.parametrize("n_step", [2, 5])
def test_n_step_samples_equal_a_plain_n_step_buffer(n_step):
    env = FrameStackObservation(LineTrackWorld(image_shape=(12, 16), pixel_noise=30.0, max_steps=40), 4)
    steps = _rollout(env, 500, seed=1)  # several episodes: the windows flush at each end
    shape = (4, 12, 16)
    stored = FrameStackReplay(200, shape, n_step=n_step, gamma=0.9)
    plain = ReplayBuffer(200, shape, obs_dtype=np.uint8, n_step=n_step, gamma=0.9)
    for step in steps:
        stored.add(*step)
        plain.add(*step)
    assert len(stored) == len(plain) == 200
    _same_samples(stored, plain)
    for k in range(3):
        a, b = stored.sample(64, np.random.default_rng(k)), plain.sample(64, np.random.default_rng(k))
        np.testing.assert_array_equal(a["discount"], b["discount"])
    assert set(np.unique(stored.discount)) <= {np.float32(0.9**j) for j in range(1, n_step + 1)}


def test_non_stacked_observations_are_stored_whole_and_exactly():
    rng = np.random.default_rng(3)
    stored = FrameStackReplay(50, (3, 2, 2), frame_capacity=60)
    plain = ReplayBuffer(50, (3, 2, 2), obs_dtype=np.uint8)
    for _ in range(120):  # unrelated random observations: nothing can be shared
        obs, next_obs = rng.integers(0, 4, (2, 3, 2, 2)).astype(np.uint8)
        step = (obs, int(rng.integers(4)), float(rng.standard_normal()), next_obs, bool(rng.random() < 0.1))
        stored.add(*step)
        plain.add(*step)
    # 60 frame slots hold at most 10 transitions of up to 6 new frames each; older ones were dropped
    assert 0 < len(stored) <= 10
    for k in range(5):
        a = stored.sample(32, np.random.default_rng(k))
        # every sampled transition equals the plain buffer's copy of the same step
        age = (stored.pos - a["indices"] - 1) % stored.capacity
        rows = (plain.pos - 1 - age) % plain.capacity
        np.testing.assert_array_equal(a["obs"], plain.obs[rows])
        np.testing.assert_array_equal(a["next_obs"], plain.next_obs[rows])
        np.testing.assert_array_equal(a["rewards"], plain.rewards[rows])


def test_100k_transitions_of_4x48x64_fit_in_400_mb():
    tracemalloc.start()
    try:
        replay = FrameStackReplay(100_000, (4, 48, 64))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert replay.nbytes <= 400e6 and peak <= 400e6, (replay.nbytes, peak)
    plain_bytes = 2 * 100_000 * 4 * 48 * 64
    assert replay.nbytes < plain_bytes / 7  # a plain buffer: 2.46 GB


def test_frame_replay_errors():
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="n_step must be an integer >= 1"):
            FrameStackReplay(10, (4, 2, 2), n_step=bad)
    with pytest.raises(ValueError, match=r"frame_capacity must be >= 2k \+ n_step - 1 = 10"):
        FrameStackReplay(10, (4, 2, 2), n_step=3, frame_capacity=9)
    with pytest.raises(ValueError, match="k, \\*frame_shape"):
        FrameStackReplay(10, 5)
    with pytest.raises(ValueError, match="shape"):
        FrameStackReplay(10, (4, 2, 2)).add(np.zeros((4, 2, 3)), 0, 0.0, np.zeros((4, 2, 3)), False)
    with pytest.raises(ValueError, match="empty"):
        FrameStackReplay(10, (4, 2, 2)).sample(1, np.random.default_rng(0))


def test_dqn_trains_on_uint8_frame_stacks_and_round_trips(tmp_path):
    env = FrameStackObservation(LineTrackWorld(image_shape=(12, 16)), 4)
    agent = DQN((4, 12, 16), 4, network=NET, obs_dtype="uint8", replay="frames", batch_size=8,
                buffer_size=500, learning_starts=50, train_freq=2, target_update=40, seed=0)
    assert agent.obs_shape == (4, 12, 16) and agent.replay.frames.dtype == np.uint8
    obs, _ = env.reset(seed=0)
    action = agent.start(obs)
    for _ in range(150):
        obs, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            agent.end(reward, obs, terminated)
            obs, _ = env.reset()
            action = agent.start(obs)
        else:
            action = agent.step(reward, obs)
    assert agent.updates > 0 and np.isfinite(agent.online.flat_params).all()
    assert agent.config()["obs_dim"] == [4, 12, 16] and agent.config()["obs_dtype"] == "uint8"
    path = agent.save(tmp_path / "d3qn.npz")
    twin = DQN.load(path)
    assert twin.obs_shape == (4, 12, 16) and twin.replay_kind == "frames"
    np.testing.assert_array_equal(twin.online.flat_params, agent.online.flat_params)
    np.testing.assert_array_equal(twin.q_values(obs), agent.q_values(obs))
    assert 0 <= twin.greedy(obs) < 4


def test_flat_dqn_config_is_unchanged():
    agent = DQN(4, 2, hidden=(8,), seed=0)
    assert agent.obs_dim == 4 and agent.obs_shape == (4,)
    assert agent.config()["obs_dim"] == 4 and agent.config()["obs_dtype"] is None
    assert agent.replay.obs.dtype == np.float32
    with pytest.raises(ValueError, match="frames"):
        DQN(4, 2, hidden=(8,), replay="frames")
    with pytest.raises(ValueError, match="need a network config"):
        DQN((4, 6, 8), 2)
    assert DQN((4,), 2, hidden=(8,), seed=0).online.sizes == (4, 8, 2)
