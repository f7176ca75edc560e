"""LiDAR teaching figures draw the cells and segments they are handed, in world coordinates."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes

from rlnav_edu.lidar import beam_cells, boundary_segments
from rlnav_edu.maps import OccupancyMap, load_map
from rlnav_edu.plotting import plot_beam_cells, plot_boundary_segments


def small_map():
    occupied = np.zeros((6, 8), bool)
    occupied[0, :] = occupied[-1, :] = occupied[:, 0] = occupied[:, -1] = True
    occupied[2, 4] = True
    return OccupancyMap(occupied, resolution=0.5)


def test_plot_beam_cells_draws_one_square_per_cell_and_the_beam():
    grid = small_map()
    pose = (0.8, 0.8, 0.3)
    rows, cols, distances = beam_cells(grid, pose, 0.2, 10.0)
    ax = plot_beam_cells(grid, pose, 0.2, rows, cols, distances)
    assert isinstance(ax, Axes)
    assert tuple(ax.images[0].get_extent()) == grid.extent
    assert len(ax.patches) == len(rows)
    (beam,) = [line for line in ax.lines if line.get_label() == "beam"]
    end = np.array(pose[:2]) + distances[-1] * np.array([np.cos(0.5), np.sin(0.5)])
    np.testing.assert_allclose([beam.get_xdata()[1], beam.get_ydata()[1]], end)
    with pytest.raises(ValueError, match="equal-length"):
        plot_beam_cells(grid, pose, 0.2, rows, cols[:-1], distances)
    plt.close("all")


def test_plot_boundary_segments_splits_facing_from_facing_away():
    room = load_map("room")
    endpoints, normals = boundary_segments(room)
    sensor = (1.6, 2.2)
    ax = plot_boundary_segments(room, endpoints, normals, sensor=sensor)
    facing, away = ax.collections
    n_facing = int(np.sum(np.einsum("ij,ij->i", normals, endpoints[:, 0] - np.array(sensor)) > 0))
    assert len(facing.get_segments()) == n_facing
    assert len(away.get_segments()) == len(endpoints) - n_facing
    # The room's inner wall faces are all seen from inside.
    assert 0 < n_facing < len(endpoints)
    plt.close("all")


def test_boundary_segments_outline_a_single_obstacle():
    occupied = np.zeros((4, 4), bool)
    occupied[1, 2] = True                       # x in [2, 3], y in [2, 3] with 1 m cells
    endpoints, normals = boundary_segments(OccupancyMap(occupied, resolution=1.0))
    boxes = {tuple(np.round(e.ravel(), 12)) for e in endpoints}
    assert (2.0, 2.0, 2.0, 3.0) in boxes and (3.0, 2.0, 3.0, 3.0) in boxes      # its left and right sides
    assert (2.0, 2.0, 3.0, 2.0) in boxes and (2.0, 3.0, 3.0, 3.0) in boxes      # bottom and top
    assert len(endpoints) == 8                  # + the four sides of the map border
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
