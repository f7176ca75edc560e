"""LiDAR scans per second: the exact fast path vs plain numpy fixed-step ray marching.

Run ``python -m pytest tests/benchmarks/test_bench_lidar.py --benchmark-enable -s``.

Groups:

* ``lidar-360`` — 360 beams at 12 m (the S1 sensor) on a 200 x 200 map (0.05 m cells,
  a wall ring and 30 random rectangular obstacles, fixed seed).
* ``lidar-24`` — 24 beams at 3.5 m (the TurtleBot3-like sensor) on the bundled ``room``
  (100 x 100 cells of 0.05 m, NavWorld's default map).
* ``lidar-360-cave`` — 360 beams at 12 m on a cluttered 200 x 200 cave with ragged walls
  (≈ 6,000 boundary segments), where culling pairs by angle matters.

Each round scans from the same 50 free poses, so scans/s = 50 / (mean round time).
With benchmarks enabled, the ``ours`` tests also time both sides *interleaved* in
this process (the shared machines drift between runs) and print the ratio of the
fastest blocks, kept in ``extra_info``. The baseline is what a user would write first: sample every beam
at fixed steps of half a cell, look the samples up in the grid, take the first
occupied one. It is not exact (errors up to a step); ours is exact.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from rlnav_edu.lidar import Lidar, cast_rays, scan_reference
from rlnav_edu.maps import OccupancyMap, load_map

N_POSES = 50


def benchmark_map(n_cells: int = 200, n_obstacles: int = 30, seed: int = 0) -> OccupancyMap:
    rng = np.random.default_rng(seed)
    occupied = np.zeros((n_cells, n_cells), bool)
    occupied[0, :] = occupied[-1, :] = occupied[:, 0] = occupied[:, -1] = True
    for _ in range(n_obstacles):
        height, width = rng.integers(3, max(4, n_cells // 8), 2)
        row = rng.integers(1, n_cells - height - 1)
        col = rng.integers(1, n_cells - width - 1)
        occupied[row:row + height, col:col + width] = True
    return OccupancyMap(occupied, resolution=0.05, name=f"bench-{n_cells}")


def cave_map(n_cells: int = 200, seed: int = 0) -> OccupancyMap:
    """A cluttered map with ragged walls (cellular-automaton caves): thousands of boundary segments."""
    rng = np.random.default_rng(seed)
    occupied = rng.random((n_cells, n_cells)) < 0.45
    for _ in range(5):                           # a cell becomes rock with >= 5 rock cells in its 3x3
        padded = np.pad(occupied, 1, constant_values=True).astype(int)
        neighbours = sum(padded[1 + dr:n_cells + 1 + dr, 1 + dc:n_cells + 1 + dc]
                         for dr in (-1, 0, 1) for dc in (-1, 0, 1))
        occupied = neighbours >= 5
    return OccupancyMap(occupied, resolution=0.05, name=f"cave-{n_cells}")


def free_poses(grid_map: OccupancyMap, n: int = N_POSES, seed: int = 1) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid_map.occupied)
    poses = []
    for row, col in free[rng.choice(len(free), n, replace=False)]:
        x, y = grid_map.cell_to_world(row, col)
        h = grid_map.resolution
        jitter = rng.uniform(-0.4, 0.4, 2) * h
        poses.append((x + jitter[0], y + jitter[1], rng.uniform(-math.pi, math.pi)))
    return poses


def march_scan(grid_map: OccupancyMap, pose, angles, max_range: float, step: float) -> np.ndarray:
    """Baseline: fixed-step ray marching, vectorised over beams and steps (not exact)."""
    x, y, theta = pose
    phi = theta + angles
    distances = np.arange(step, max_range + 0.5 * step, step)
    xs = x + distances[None, :] * np.cos(phi)[:, None]
    ys = y + distances[None, :] * np.sin(phi)[:, None]
    cols = np.floor((xs - grid_map.origin[0]) / grid_map.resolution).astype(int)
    rows = grid_map.n_rows - 1 - np.floor((ys - grid_map.origin[1]) / grid_map.resolution).astype(int)
    inside = (rows >= 0) & (rows < grid_map.n_rows) & (cols >= 0) & (cols < grid_map.n_cols)
    hit = np.ones(xs.shape, bool)
    hit[inside] = grid_map.occupied[rows[inside], cols[inside]]
    first = hit.argmax(axis=1)
    return np.where(hit.any(axis=1), distances[first], max_range)


CASES = {
    "lidar-360": (benchmark_map(200), Lidar.s1(noise_std=0.0)),
    "lidar-24": (load_map("room"), Lidar.turtlebot3()),
    "lidar-360-cave": (cave_map(200), Lidar.s1(noise_std=0.0)),
}


def _ours(grid_map, lidar, poses):
    return [lidar.scan(grid_map, pose) for pose in poses]


def _baseline(grid_map, lidar, poses):
    step = 0.5 * grid_map.resolution
    return [march_scan(grid_map, pose, lidar.angles, lidar.max_range, step) for pose in poses]


def _interleaved_ratio(grid_map, lidar, poses, blocks: int = 15) -> tuple[float, float]:
    """Per-scan times [s] of baseline and ours, timed in alternating blocks: the fastest block
    of each (the least disturbed by other processes on a shared machine)."""
    times = {"ours": [], "baseline": []}
    for _ in range(blocks):
        for name, run in (("baseline", _baseline), ("ours", _ours)):
            start = time.perf_counter()
            run(grid_map, lidar, poses)
            times[name].append((time.perf_counter() - start) / len(poses))
    return min(times["baseline"]), min(times["ours"])


@pytest.mark.parametrize("group", list(CASES))
def test_fast_path_is_exact_on_the_benchmark_maps(group):
    grid_map, lidar = CASES[group]
    for pose in free_poses(grid_map, 5):
        fast = cast_rays(grid_map, pose, lidar.angles, lidar.max_range)
        np.testing.assert_allclose(fast, scan_reference(grid_map, pose, lidar.angles, lidar.max_range),
                                   rtol=0, atol=1e-12)
        # The baseline is mostly within a step of the truth, but not exact.
        step = 0.5 * grid_map.resolution
        error = np.abs(march_scan(grid_map, pose, lidar.angles, lidar.max_range, step) - fast)
        assert np.median(error) <= step and error.max() > 1e-6


@pytest.mark.benchmark(group="lidar-360")
def test_lidar360_baseline_march(benchmark):
    grid_map, lidar = CASES["lidar-360"]
    benchmark(_baseline, grid_map, lidar, free_poses(grid_map))


@pytest.mark.benchmark(group="lidar-360")
def test_lidar360_ours(benchmark):
    grid_map, lidar = CASES["lidar-360"]
    poses = free_poses(grid_map)
    _ours(grid_map, lidar, poses)               # per-map precomputation, cached on the map, untimed
    benchmark(_ours, grid_map, lidar, poses)
    _report(benchmark, grid_map, lidar, poses)


@pytest.mark.benchmark(group="lidar-24")
def test_lidar24_baseline_march(benchmark):
    grid_map, lidar = CASES["lidar-24"]
    benchmark(_baseline, grid_map, lidar, free_poses(grid_map))


@pytest.mark.benchmark(group="lidar-24")
def test_lidar24_ours(benchmark):
    grid_map, lidar = CASES["lidar-24"]
    poses = free_poses(grid_map)
    _ours(grid_map, lidar, poses)
    benchmark(_ours, grid_map, lidar, poses)
    _report(benchmark, grid_map, lidar, poses)


def _report(benchmark, grid_map, lidar, poses):
    if benchmark.disabled:
        return
    baseline, ours = _interleaved_ratio(grid_map, lidar, poses)
    benchmark.extra_info.update(baseline_scans_per_s=1 / baseline, ours_scans_per_s=1 / ours,
                                ratio=baseline / ours)
    print(f"\n{lidar.n_beams} beams at {lidar.max_range} m on {grid_map.name} {grid_map.shape}: baseline "
          f"{1 / baseline:,.0f} scans/s, ours {1 / ours:,.0f} scans/s, ratio {baseline / ours:.1f}x")


@pytest.mark.benchmark(group="lidar-360-cave")
def test_lidar360_cave_baseline_march(benchmark):
    grid_map, lidar = CASES["lidar-360-cave"]
    benchmark(_baseline, grid_map, lidar, free_poses(grid_map))


@pytest.mark.benchmark(group="lidar-360-cave")
def test_lidar360_cave_ours(benchmark):
    grid_map, lidar = CASES["lidar-360-cave"]
    poses = free_poses(grid_map)
    _ours(grid_map, lidar, poses)
    benchmark(_ours, grid_map, lidar, poses)
    _report(benchmark, grid_map, lidar, poses)
