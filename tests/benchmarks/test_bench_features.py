"""Tile coding speed: the vectorised TileCoder beside a tiles3-style per-tiling Python loop.

Run with ``python -m pytest tests/benchmarks/test_bench_features.py --benchmark-enable``.
The loop below is written the way Sutton's ``tiles3.py`` computes tiles (quantise each
float once, then one Python pass per tiling over the dimensions), extended with the same
scaling, clipping, wrapping and flat indexing as :class:`rlnav_edu.features.TileCoder`,
so both return identical indices (``tests/test_features.py`` checks that).
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

from rlnav_edu.agents.linear import LinearSarsa
from rlnav_edu.experiments import train
from rlnav_edu.features import TileCoder


def tiles3_style_indices(coder: TileCoder, obs) -> list[int]:
    """Active indices of ``obs`` by a per-tiling Python loop (the reference implementation)."""
    n, T, d = coder.n_tilings, coder.tiles_per_dim, coder.n_dims
    cap = n * T
    quantised = []
    for i in range(d):
        u = (float(obs[i]) - float(coder.low[i])) * (cap / (float(coder.high[i]) - float(coder.low[i])))
        if coder.wrap[i]:
            q = int(u % cap)
            quantised.append(0 if q >= cap else q)
        else:
            quantised.append(int(min(max(u, 0.0), float(cap))))
    offsets = coder.offsets.tolist()
    indices = []
    for tiling in range(n):
        index = 0
        for i in reversed(range(d)):
            c = (quantised[i] + offsets[tiling][i]) // n
            if coder.wrap[i]:
                c %= T
            index = index * (T + 1) + c
        indices.append(tiling * (T + 1) ** d + index)
    return indices


@pytest.fixture(scope="module")
def mountain_car_coder():
    return TileCoder([-1.2, -0.07], [0.6, 0.07], n_tilings=8, tiles_per_dim=8)


OBS = np.array([-0.5234, 0.0123])


@pytest.mark.benchmark(group="tile-coding-one-observation")
def test_bench_tiles3_style_loop(benchmark, mountain_car_coder):
    result = benchmark(tiles3_style_indices, mountain_car_coder, OBS)
    assert result == mountain_car_coder(OBS).tolist()


@pytest.mark.benchmark(group="tile-coding-one-observation")
def test_bench_tilecoder(benchmark, mountain_car_coder):
    result = benchmark(mountain_car_coder, OBS)
    assert result.tolist() == tiles3_style_indices(mountain_car_coder, OBS)


def tiles3_style_hashed(coder: TileCoder, obs, size: int) -> list[int]:
    """tiles3's hashing mode: per tiling, hash the coordinate tuple into ``size`` entries."""
    n, T, d = coder.n_tilings, coder.tiles_per_dim, coder.n_dims
    cap = n * T
    quantised = [int(min(max((float(obs[i]) - float(coder.low[i]))
                             * (cap / (float(coder.high[i]) - float(coder.low[i]))), 0.0), float(cap)))
                 for i in range(d)]
    offsets = coder.offsets.tolist()
    indices = []
    for tiling in range(n):
        coords = [tiling]
        for i in range(d):
            coords.append((quantised[i] + offsets[tiling][i]) // n)
        indices.append(hash(tuple(coords)) % size)
    return indices


SIX_D = np.array([0.1, -0.3, 0.7, 0.2, -0.9, 0.5])


@pytest.fixture(scope="module")
def six_d_coder():
    return TileCoder(-np.ones(6), np.ones(6), n_tilings=32, tiles_per_dim=4)


@pytest.fixture(scope="module")
def six_d_hashed():
    return TileCoder(-np.ones(6), np.ones(6), n_tilings=32, tiles_per_dim=4, size=4096)


@pytest.mark.benchmark(group="tile-coding-6d-32-tilings")
def test_bench_tiles3_style_loop_6d(benchmark, six_d_coder):
    result = benchmark(tiles3_style_indices, six_d_coder, SIX_D)
    assert result == six_d_coder(SIX_D).tolist()


@pytest.mark.benchmark(group="tile-coding-6d-32-tilings")
def test_bench_tilecoder_6d(benchmark, six_d_coder):
    result = benchmark(six_d_coder, SIX_D)
    assert result.tolist() == tiles3_style_indices(six_d_coder, SIX_D)


@pytest.mark.benchmark(group="tile-coding-6d-32-tilings-hashed")
def test_bench_tiles3_style_hashed_6d(benchmark, six_d_hashed):
    result = benchmark(tiles3_style_hashed, six_d_hashed, SIX_D, 4096)
    assert len(result) == 32


@pytest.mark.benchmark(group="tile-coding-6d-32-tilings-hashed")
def test_bench_tilecoder_6d_hashed(benchmark, six_d_hashed):
    result = benchmark(six_d_hashed, SIX_D)
    assert len(set(result.tolist())) == 32


@pytest.mark.benchmark(group="mountain-car-training")
def test_bench_mountain_car_training_steps(benchmark):
    """Full training loop: 20 episodes of linear SARSA on MountainCar-v0; reports steps/s."""
    measured = {}

    def run():
        env = gym.make("MountainCar-v0", max_episode_steps=10_000)
        coder = TileCoder.from_space(env.observation_space, n_tilings=8, tiles_per_dim=8)
        agent = LinearSarsa(coder, 3, alpha=0.5 / 8, gamma=1.0, epsilon=0.0, seed=0)
        start = time.perf_counter()
        frame = train(agent, env, 20, seed=0)
        elapsed = time.perf_counter() - start
        measured["steps"] = int(frame["length"].sum())
        measured["steps_per_s"] = measured["steps"] / elapsed
        return frame

    frame = benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(measured)
    assert len(frame) == 20
