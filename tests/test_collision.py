"""Collision geometry against brute force over every occupied cell and analytic contacts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlnav_edu.collision import (
    _checker,
    cell_clearance_bounds,
    disk_collides,
    distance_to_obstacles,
    free_components,
    inflate,
    max_substep,
    reachable,
    sweep_arc,
)
from rlnav_edu.kinematics import diff_drive_exact
from rlnav_edu.maps import OccupancyMap


def brute_distance(grid_map: OccupancyMap, point) -> float:
    """Distance to the nearest occupied rectangle or the map's outside, over every cell."""
    px, py = point
    x0, x1, y0, y1 = grid_map.extent
    border = min(px - x0, x1 - px, py - y0, y1 - py)
    if border <= 0:
        return 0.0
    rows, cols = np.nonzero(grid_map.occupied)
    if rows.size == 0:
        return border
    cx, cy = grid_map.cell_to_world(rows, cols)
    h = grid_map.resolution / 2
    dx = np.maximum(np.abs(px - cx) - h, 0.0)
    dy = np.maximum(np.abs(py - cy) - h, 0.0)
    return min(border, float(np.sqrt(dx * dx + dy * dy).min()))


def random_map(seed: int, shape=(24, 31), density=0.12, resolution=0.05) -> OccupancyMap:
    rng = np.random.default_rng(seed)
    return OccupancyMap(rng.random(shape) < density, resolution=resolution, origin=(-0.4, 0.25))


def room(n=40, resolution=0.05) -> OccupancyMap:
    occupied = np.zeros((n, n), bool)
    occupied[0], occupied[-1], occupied[:, 0], occupied[:, -1] = True, True, True, True
    return OccupancyMap(occupied, resolution=resolution)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cap", [0.03, 0.1, 0.17])
def test_distance_matches_brute_force(seed, cap):
    grid_map = random_map(seed)
    rng = np.random.default_rng(10 + seed)
    x0, x1, y0, y1 = grid_map.extent
    points = np.column_stack([rng.uniform(x0 - 0.1, x1 + 0.1, 400), rng.uniform(y0 - 0.1, y1 + 0.1, 400)])
    expected = np.array([brute_distance(grid_map, p) for p in points])
    w_cap = math.ceil(cap / grid_map.resolution) * grid_map.resolution
    got = distance_to_obstacles(grid_map, points, cap)
    np.testing.assert_allclose(got, np.minimum(expected, w_cap), rtol=0, atol=1e-12)


def test_touching_is_not_a_collision():
    # Dyadic numbers, so every distance below is exact in floating point.
    occupied = np.zeros((16, 16), bool)
    occupied[11, 4] = True  # the cell x in [0.5, 0.625], y in [0.5, 0.625] at resolution 0.125
    grid_map = OccupancyMap(occupied, resolution=0.125)
    side = (0.25, 0.5625)
    assert distance_to_obstacles(grid_map, side, 0.5) == 0.25
    assert not disk_collides(grid_map, side, 0.25)                 # exactly touching the left side
    assert disk_collides(grid_map, side, 0.25 + 1e-12)
    corner = (0.625 + 0.375, 0.625 + 0.5)                          # 0.625 from the top-right corner
    assert distance_to_obstacles(grid_map, corner, 0.7) == 0.625
    assert disk_collides(grid_map, corner, 0.625 + 1e-12) and not disk_collides(grid_map, corner, 0.625)


def test_outside_of_the_map_is_occupied():
    grid_map = OccupancyMap(np.zeros((10, 20), bool), resolution=0.1)
    assert disk_collides(grid_map, (-0.01, 0.5), 0.05)
    assert disk_collides(grid_map, (0.0, 0.5), 0.05)
    assert disk_collides(grid_map, (0.04, 0.5), 0.05)       # overlaps the left border
    assert not disk_collides(grid_map, (0.05, 0.5), 0.05)
    assert distance_to_obstacles(grid_map, (1.0, 0.97), 0.2) == pytest.approx(0.03)
    assert disk_collides(grid_map, np.zeros((2, 3, 2)), 0.1).shape == (2, 3)


@pytest.mark.parametrize("radius", [0.02, 0.05, 0.1, 0.137])
def test_scalar_checker_agrees_with_vectorised_test(radius):
    grid_map = random_map(4)
    rng = np.random.default_rng(5)
    x0, x1, y0, y1 = grid_map.extent
    points = np.column_stack([rng.uniform(x0 - 0.05, x1 + 0.05, 3000),
                              rng.uniform(y0 - 0.05, y1 + 0.05, 3000)])
    reach = radius + 0.013
    checker = _checker(grid_map, reach)
    scalar = np.array([checker.collides(x, y, radius) for x, y in points])
    np.testing.assert_array_equal(scalar, disk_collides(grid_map, points, radius))
    clearance = np.array([checker.clearance(x, y) for x, y in points])
    exact = np.array([brute_distance(grid_map, p) for p in points])
    near = exact < reach
    np.testing.assert_allclose(clearance[near], exact[near], rtol=0, atol=1e-12)   # exact below reach
    assert np.all(clearance[~near] >= reach) and np.all(clearance <= exact + 1e-12)  # else a lower bound


def _clearance_over_every_rectangle(checker, x, y):
    """_DiskChecker.clearance without its early exit: the minimum over all of the cell's rectangles."""
    i = math.floor((x - checker.x0) / checker.res) + checker.pad
    j = math.floor((y - checker.y0) / checker.res) + checker.pad
    bounds = checker.bounds
    if not (0 <= j < bounds.shape[0] and 0 <= i < bounds.shape[1]):
        return 0.0
    if bounds[j, i] >= checker.reach:
        return float(bounds[j, i])
    if checker.occupied[j, i]:
        return 0.0
    best = checker.cap * checker.cap
    for _, x_lo, x_hi, y_lo, y_hi in checker.near[j, i]:
        dx = x_lo - x if x < x_lo else (x - x_hi if x > x_hi else 0.0)
        dy = y_lo - y if y < y_lo else (y - y_hi if y > y_hi else 0.0)
        best = min(best, dx * dx + dy * dy)
    return math.sqrt(best)


@pytest.mark.parametrize("reach", [0.03, 0.137, 0.32])
def test_scalar_checker_early_exit_changes_no_bit(reach):
    """The checker stops at the first rectangle whose distance bound cannot beat its best; every
    query, on grid lines included, equals the minimum over all the rectangles to the bit."""
    grid_map = random_map(8)
    checker = _checker(grid_map, reach)
    for rects in checker.near.values():   # nearest first, each bound a lower bound of its distance
        assert [r[0] for r in rects] == sorted(r[0] for r in rects)
    rng = np.random.default_rng(9)
    x0, x1, y0, y1 = grid_map.extent
    xs = rng.uniform(x0 - 0.05, x1 + 0.05, 4000)
    ys = rng.uniform(y0 - 0.05, y1 + 0.05, 4000)
    res = grid_map.resolution
    xs[:800] = x0 + np.round((xs[:800] - x0) / res) * res        # on vertical grid lines
    ys[400:1200] = y0 + np.round((ys[400:1200] - y0) / res) * res  # on horizontal ones (and corners)
    for x, y in zip(xs.tolist(), ys.tolist()):
        assert checker.clearance(x, y) == _clearance_over_every_rectangle(checker, x, y), (x, y)


def test_cell_clearance_bounds_are_lower_bounds():
    grid_map = random_map(6)
    bounds, pad = cell_clearance_bounds(grid_map, 0.2)
    rng = np.random.default_rng(7)
    x0, x1, y0, y1 = grid_map.extent
    points = np.column_stack([rng.uniform(x0, x1, 2000), rng.uniform(y0, y1, 2000)])
    i = np.floor((points[:, 0] - x0) / grid_map.resolution).astype(int) + pad
    j = np.floor((points[:, 1] - y0) / grid_map.resolution).astype(int) + pad
    exact = np.array([brute_distance(grid_map, p) for p in points])
    assert np.all(bounds[j, i] <= exact + 1e-12)
    open_bounds, open_pad = cell_clearance_bounds(room(n=40), 0.2)
    assert open_bounds[20 + open_pad, 20 + open_pad] >= 0.2        # the middle of an empty room
    assert open_bounds[open_pad, open_pad] == 0.0                   # a wall cell


def fine_first_contact(grid_map, pose, v, omega, dt, radius, n=8_000):
    """First colliding time on a very fine grid of the arc (brute-force distances)."""
    times = np.linspace(0.0, dt, n + 1)
    poses = diff_drive_exact(np.asarray(pose, float), v, omega, times)
    hits = np.flatnonzero(distance_to_obstacles(grid_map, poses[:, :2], radius) < radius)
    return None if hits.size == 0 else times[hits[0]]


def test_one_cell_wall_is_not_tunnelled_at_high_speed():
    occupied = np.zeros((20, 60), bool)
    occupied[:, 30] = True                    # a 0.05 m wall at x in [1.5, 1.55]
    grid_map = OccupancyMap(occupied, resolution=0.05)
    pose = np.array([1.2, 0.5, 0.0])
    # 10 m/s for 0.1 s: the end pose (2.2, 0.5) is free, far beyond the wall.
    assert not disk_collides(grid_map, (2.2, 0.5), 0.1)
    stop, collided, t = sweep_arc(grid_map, pose, 10.0, 0.0, 0.1, 0.1)
    assert collided
    assert not disk_collides(grid_map, stop[:2], 0.1)
    np.testing.assert_allclose(stop, diff_drive_exact(pose, 10.0, 0.0, t), atol=1e-15)
    assert 1.4 - 1e-4 <= stop[0] <= 1.4            # contact at x = 1.5 - r
    assert stop[1] == pytest.approx(0.5) and stop[2] == 0.0


def test_stop_pose_is_on_the_arc_and_touches_the_obstacle():
    grid_map = random_map(8, shape=(40, 40), density=0.04)
    rng = np.random.default_rng(9)
    radius = 0.08
    checked = collided_count = 0
    while checked < 40:
        x0, x1, y0, y1 = grid_map.extent
        pose = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)])
        if disk_collides(grid_map, pose[:2], radius):
            continue
        v, omega, dt = rng.uniform(0.2, 1.5), rng.uniform(-3, 3), rng.uniform(0.1, 1.0)
        checked += 1
        stop, collided, t = sweep_arc(grid_map, pose, v, omega, dt, radius)
        np.testing.assert_allclose(stop, diff_drive_exact(pose, v, omega, t), atol=1e-12)
        assert not disk_collides(grid_map, stop[:2], radius)
        contact = fine_first_contact(grid_map, pose, v, omega, dt, radius)
        if contact is None:
            assert not collided and t == dt
            continue
        collided_count += 1
        assert collided
        # located to the refinement tolerance (1e-4 m of path) before the first contact
        assert t <= contact + 1e-12
        assert (contact - t) * v <= 1e-4 + dt / 8_000 * v
        assert distance_to_obstacles(grid_map, stop[:2], 1.0) - radius <= 1e-4 + 1e-9
    assert collided_count >= 8


def test_sweep_in_open_space_equals_the_exact_arc():
    grid_map = room(n=100)
    pose = np.array([2.5, 2.5, 0.3])
    for v, omega in [(0.15, 1.5), (0.3, 0.0), (0.0, -2.0), (-0.2, 0.8)]:
        stop, collided, t = sweep_arc(grid_map, pose, v, omega, 0.25, 0.1)
        assert not collided and t == 0.25
        np.testing.assert_array_equal(stop, diff_drive_exact(pose, v, omega, 0.25))


def test_sweep_near_a_wall_takes_the_sampled_path_and_stops():
    grid_map = room(n=40)                  # walls at x in [0, 0.05] and [1.95, 2.0]
    pose = np.array([1.8, 1.0, 0.0])       # 0.15 m from the right wall
    stop, collided, t = sweep_arc(grid_map, pose, 0.3, 0.0, 0.5, 0.1)
    assert collided and 1.85 - 1e-4 <= stop[0] <= 1.85
    assert t == pytest.approx((stop[0] - 1.8) / 0.3)


def test_a_graze_between_samples_is_found():
    # A 45° path passes the top-right corner (1.05, 1.0) of one cell 0.3 mm closer than r:
    # the overlap lasts 15.5 mm of path, between two samples 25 mm apart, both of them free.
    occupied = np.zeros((40, 40), bool)
    occupied[20, 20] = True                       # x in [1.0, 1.05], y in [0.95, 1.0]
    grid_map = OccupancyMap(occupied, resolution=0.05)
    radius, depth = 0.1, 3e-4
    corner = np.array([1.05, 1.0])
    closest = corner + (radius - depth) * np.array([1.0, 1.0]) / math.sqrt(2)
    direction = np.array([1.0, -1.0]) / math.sqrt(2)
    start = closest - 0.0375 * direction          # the closest approach is mid-way between samples
    pose = np.array([*start, -math.pi / 4])
    samples = diff_drive_exact(pose, 0.075, 0.0, np.array([0.025, 0.05, 0.075]) / 0.075)
    assert not disk_collides(grid_map, samples[:, :2], radius).any()    # sampling alone misses it
    stop, collided, t = sweep_arc(grid_map, pose, 0.075, 0.0, 1.0, radius)
    assert collided
    assert not disk_collides(grid_map, stop[:2], radius)
    entry = 0.0375 - math.sqrt(radius**2 - (radius - depth) ** 2)    # path length to first contact
    assert entry - 1e-4 <= t * 0.075 <= entry
    np.testing.assert_allclose(stop, diff_drive_exact(pose, 0.075, 0.0, t), atol=1e-15)


def test_a_path_along_a_wall_at_the_radius_is_free():
    grid_map = room(n=40)                  # the bottom wall's face is at y = 0.05
    pose = np.array([0.5, 0.15 + 1e-9, 0.0])
    stop, collided, t = sweep_arc(grid_map, pose, 0.2, 0.0, 1.0, 0.1)
    assert not collided and t == 1.0 and stop[0] == pytest.approx(0.7)


def test_collided_start_returns_start():
    grid_map = room()
    stop, collided, t = sweep_arc(grid_map, (0.05, 1.0, 0.0), 0.1, 0.0, 0.1, 0.1)
    assert collided and t == 0.0 and stop[0] == 0.05


@settings(max_examples=60, deadline=None)
@given(st.floats(0.11, 1.89), st.floats(0.11, 1.89), st.floats(-math.pi, math.pi),
       st.floats(-2.0, 2.0), st.floats(-4.0, 4.0))
def test_sweep_never_returns_a_colliding_pose(x, y, theta, v, omega):
    grid_map = random_map(11, shape=(40, 40), density=0.05)
    if disk_collides(grid_map, (x, y), 0.1):
        return
    stop, _, _ = sweep_arc(grid_map, (x, y, theta), v, omega, 0.5, 0.1)
    assert np.all(np.isfinite(stop))
    assert not disk_collides(grid_map, stop[:2], 0.1)


def test_max_substep():
    assert max_substep(0.1, 0.05) == 0.025
    assert max_substep(0.02, 0.05) == 0.01


def test_inflate_blocks_cells_within_the_radius():
    grid_map = room(n=20, resolution=0.1)     # walls one cell thick
    inflated = inflate(grid_map, 0.15)
    # centres at x = 0.15 (col 1) are 0.05 from the wall; col 2 at 0.15 exactly (touching: free).
    assert inflated.occupied[10, 1] and not inflated.occupied[10, 2]
    assert inflated.occupied.sum() == 400 - 16 * 16
    assert inflated.shape == grid_map.shape and inflated.resolution == 0.1
    # cached per radius on the (read-only) map: the same object again, a fresh one per radius
    assert inflate(grid_map, 0.15) is inflated and inflate(grid_map, 0.25) is not inflated
    assert not inflated.occupied.flags.writeable and inflated._cache is not grid_map._cache
    assert np.array_equal(inflate(room(n=20, resolution=0.1), 0.15).occupied, inflated.occupied)


def door_map(door_cells: int) -> OccupancyMap:
    occupied = np.zeros((30, 61), bool)
    occupied[0], occupied[-1], occupied[:, 0], occupied[:, -1] = True, True, True, True
    occupied[:, 30] = True
    top = 15 - door_cells // 2
    occupied[top: top + door_cells, 30] = False
    return OccupancyMap(occupied, resolution=0.05)


def test_components_split_by_a_narrow_door():
    radius = 0.1
    narrow, wide = door_map(3), door_map(6)   # 0.15 m and 0.30 m doors for a 0.2 m disk
    left, right = (0.5, 0.75), (2.5, 0.75)
    assert not reachable(narrow, radius, left, right)
    assert reachable(wide, radius, left, right)
    labels = free_components(narrow, radius)
    assert labels.max() == 1 and labels.min() == -1
    assert free_components(narrow, radius) is labels          # cached on the map
    assert not reachable(narrow, radius, left, (-1.0, 0.5))    # outside the map


def test_errors_say_what_was_expected():
    grid_map = room()
    with pytest.raises(ValueError, match="radius must be a positive"):
        disk_collides(grid_map, (1.0, 1.0), 0.0)
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 2\)"):
        distance_to_obstacles(grid_map, [1.0, 1.0, 0.0], 0.1)
