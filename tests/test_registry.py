"""Every registered rlnav_edu world, discovered from gymnasium's registry.

New presets are covered automatically: ``check_env`` with warnings as errors,
same-seed rollouts, every declared render mode, a pickle round trip (process
pools and Dask ship environments by pickling) and ``gymnasium.make_vec``.
"""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.worlds.presets import PRESETS

#: Ids that cannot be made without an argument, and the argument the tests use.
REQUIRED_KWARGS: dict[str, dict] = {"rlnav_edu/Grid-v0": {"map": "four-rooms"}}

ENV_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("rlnav_edu/"))


def make(env_id: str, **kwargs) -> gym.Env:
    return gym.make(env_id, **{**REQUIRED_KWARGS.get(env_id, {}), **kwargs})


def rollout(env: gym.Env, seed: int, n_steps: int = 60) -> list:
    """Observations, rewards and flags of a rollout with seeded sampled actions."""
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    trace = [np.asarray(obs).copy()]
    for _ in range(n_steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append((np.asarray(obs).copy(), float(reward), terminated, truncated))
        assert isinstance(info.get("is_success"), bool), "info['is_success'] must be a bool"
        assert isinstance(info.get("collision"), bool), "info['collision'] must be a bool"
        if terminated or truncated:
            obs, _ = env.reset()
            trace.append(np.asarray(obs).copy())
    return trace


def assert_same_trace(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, tuple):
            np.testing.assert_array_equal(x[0], y[0])
            assert x[1:] == y[1:]
        else:
            np.testing.assert_array_equal(x, y)


def test_presets_table_is_registered():
    assert ENV_IDS, "no rlnav_edu environments are registered"
    assert set(PRESETS) <= set(ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_without_warnings(env_id):
    env = make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout(env_id):
    assert_same_trace(rollout(make(env_id), seed=3), rollout(make(env_id), seed=3))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_declared_render_modes_render(env_id):
    for mode in make(env_id).metadata.get("render_modes", []):
        if mode == "human":
            continue
        env = make(env_id, render_mode=mode)
        env.reset(seed=0)
        env.step(env.action_space.sample())
        frame = env.render()
        if mode == "rgb_array":
            assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
            assert frame.ndim == 3 and frame.shape[2] == 3
        elif mode == "ansi":
            assert isinstance(frame, str) and frame
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip_keeps_behaviour(env_id):
    env = make(env_id)
    env.reset(seed=5)
    clone = pickle.loads(pickle.dumps(env))
    assert_same_trace(rollout(env, seed=7, n_steps=30), rollout(clone, seed=7, n_steps=30))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_vec(env_id):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", **REQUIRED_KWARGS.get(env_id, {}))
    obs, _ = envs.reset(seed=0)
    assert obs.shape[0] == 2
    obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
    assert reward.shape == (2,) and terminated.shape == (2,) and truncated.shape == (2,)
    envs.close()
