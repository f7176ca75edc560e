"""GridWorld steps per second beside gymnasium's own toy_text worlds, in the same run.

Both sides are made with ``gymnasium.make`` (as users call them: ours carries the
``TimeLimit`` wrapper, ``CliffWalking-v1`` does not) and replay the same seeded
random action sequence, resetting on termination or truncation.
Measure with ``python -m pytest tests/benchmarks/test_bench_grid.py --benchmark-enable``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from tests.benchmarks.rollout import replay

N_STEPS = 20_000
ACTIONS = np.random.default_rng(0).integers(0, 4, N_STEPS).tolist()


@pytest.mark.benchmark(group="grid-step-cliff")
def test_bench_gymnasium_cliff_walking_v1(benchmark):
    env = gym.make("CliffWalking-v1")
    assert benchmark(replay, env, ACTIONS) >= 0


@pytest.mark.benchmark(group="grid-step-cliff")
def test_bench_rlnav_edu_cliff_walking_v0(benchmark):
    env = gym.make("rlnav_edu/CliffWalking-v0")
    assert benchmark(replay, env, ACTIONS) >= 0


@pytest.mark.benchmark(group="grid-step-frozen-lake")
def test_bench_gymnasium_frozen_lake_v1(benchmark):
    env = gym.make("FrozenLake-v1")
    assert benchmark(replay, env, ACTIONS) > 0


@pytest.mark.benchmark(group="grid-step-frozen-lake")
def test_bench_rlnav_edu_frozen_lake_4x4_v0(benchmark):
    env = gym.make("rlnav_edu/FrozenLake4x4-v0")
    assert benchmark(replay, env, ACTIONS) > 0
