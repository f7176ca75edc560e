"""NavWorld steps per second through ``gymnasium.make``, beside CartPole-v1 in the same run.

``rlnav_edu/Nav-v0`` is the default world: the bundled 5 m room, a 24-beam exact
LiDAR, the exact swept collision test of the footprint disk, random start and goal.
Both sides go through ``gymnasium.make`` (with its wrappers) and replay a seeded
random action sequence, resetting on termination or truncation (random actions
collide often, so resets are part of the cost). CartPole-v1 is the baseline that
makes the ratio comparable across machines.
Measure with ``python -m pytest tests/benchmarks/test_bench_nav.py --benchmark-enable``
(add ``--benchmark-timer=time.process_time`` on a shared machine to time one core's CPU);
steps/s = ``N_STEPS / mean``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from tests.benchmarks.rollout import replay

N_STEPS = 5_000


def actions(n_actions: int) -> list[int]:
    return np.random.default_rng(0).integers(0, n_actions, N_STEPS).tolist()


@pytest.mark.benchmark(group="nav-step")
def test_bench_gymnasium_cartpole_v1(benchmark):
    env = gym.make("CartPole-v1")
    assert benchmark(replay, env, actions(2)) > 0


@pytest.mark.benchmark(group="nav-step")
def test_bench_rlnav_edu_nav_v0(benchmark):
    env = gym.make("rlnav_edu/Nav-v0")
    assert env.unwrapped.lidar.n_beams == 24
    assert benchmark(replay, env, actions(5)) > 0


@pytest.mark.benchmark(group="nav-step")
def test_bench_rlnav_edu_nav_v0_skid_steer_s1_actions(benchmark):
    env = gym.make("rlnav_edu/Nav-v0", robot="skid_steer", actions="s1")
    assert benchmark(replay, env, actions(6)) > 0
