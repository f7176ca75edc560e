"""Grid figures draw what they are handed, in world coordinates."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes

import rlnav_edu  # noqa: F401
from rlnav_edu.maps import OccupancyMap, load_map, parse_ascii_map
from rlnav_edu.plotting import plot_map, plot_path, plot_policy, plot_sweep_errors, plot_values
from rlnav_edu.plotting.grid import _HAZARD, _OCCUPIED


def test_plot_map_uses_world_coordinates_and_marks_cells():
    grid = OccupancyMap(np.array([[0, 1, 0], [0, 0, 0]], bool), resolution=0.5, origin=(-1.0, 2.0),
                        start=(1, 0), goal=(0, 2), hazards=np.array([[0, 0, 0], [0, 1, 0]], bool),
                        name="tiny")
    ax = plot_map(grid)
    assert isinstance(ax, Axes)
    image = ax.images[0]
    assert tuple(image.get_extent()) == grid.extent == (-1.0, 0.5, 2.0, 3.0)
    pixels = image.get_array()
    assert tuple(pixels[0, 1]) == _OCCUPIED and tuple(pixels[1, 1]) == _HAZARD
    markers = {line.get_label(): (line.get_xdata()[0], line.get_ydata()[0]) for line in ax.lines
               if line.get_label() in ("start", "goal")}
    assert markers["start"] == pytest.approx((-0.75, 2.25)) == grid.cell_to_world(1, 0)
    assert markers["goal"] == pytest.approx(grid.cell_to_world(0, 2))
    assert ax.get_title() == "tiny" and ax.get_xlabel() == "x [m]"


def test_plot_map_draws_on_a_given_axes_and_a_ros_map():
    _, ax = plt.subplots()
    assert plot_map(load_map("lab"), ax=ax) is ax
    assert tuple(ax.images[0].get_extent()) == load_map("lab").extent


def test_plot_map_writes_the_wind_under_each_column():
    windy = load_map("windy")
    texts = [t.get_text() for t in plot_map(windy).texts]
    assert texts == [str(w) for w in windy.wind]


def test_plot_values_places_state_s_in_its_cell_and_hides_walls():
    grid = parse_ascii_map("S.#\n..G")
    V = np.array([-3.0, -2.0, 99.0, -2.0, -1.0, 0.0])
    ax = plot_values(grid, V)
    values = ax.images[1].get_array()
    assert values[0, 0] == -3.0 and values[1, 1] == -1.0
    assert values.mask[0, 2] and values.mask[1, 2] and not values.mask[1, 1]  # wall and goal hidden
    labels = sorted(t.get_text() for t in ax.texts)
    assert labels == sorted(["-3", "-2", "-2", "-1"])
    assert len(ax.figure.axes) == 2  # the colour bar
    same = plot_values(grid, V.reshape(2, 3), colorbar=False, annotate=False)
    np.testing.assert_array_equal(same.images[1].get_array(), values)


def test_plot_values_rejects_a_wrong_shape():
    with pytest.raises(ValueError, match=r"V has shape \(5,\); expected \(6,\) states or \(2, 3\) cells"):
        plot_values(parse_ascii_map("S.#\n..G"), np.zeros(5))


def test_plot_policy_arrows_point_the_way_of_each_action():
    grid = parse_ascii_map("S.#\n..G")
    policy = np.array([1, 2, 0, 0, 1, 3])  # right, down, (wall), up, right, (goal)
    ax = plot_policy(grid, policy)
    arrows = ax.collections[-1]
    assert len(arrows.U) == 4  # the wall and the goal get none
    directions = np.sign(np.column_stack([arrows.U, arrows.V]))
    assert directions.tolist() == [[1, 0], [0, -1], [0, 1], [1, 0]]  # right, down, up (+y), right
    Q = np.zeros((6, 4))
    Q[np.arange(6), policy] = 1.0
    from_q = plot_policy(grid, Q).collections[-1]
    np.testing.assert_array_equal(from_q.U, arrows.U)
    np.testing.assert_array_equal(from_q.V, arrows.V)


def test_plot_policy_diagonals_and_errors():
    grid = parse_ascii_map("S.\n.G")
    arrows = plot_policy(grid, np.array([5, 6, 4, 0]), moves=8).collections[-1]
    assert np.sign(np.column_stack([arrows.U, arrows.V])).tolist() == [[1, -1], [-1, -1], [1, 1]]
    with pytest.raises(ValueError, match=r"policy must hold integer actions in 0..3"):
        plot_policy(grid, np.array([5, 6, 4, 0]))
    with pytest.raises(ValueError, match=r"Q has shape \(4, 8\); expected \(4, 4\)"):
        plot_policy(grid, np.zeros((4, 8)))
    with pytest.raises(ValueError, match=r"moves=5; expected 4 or 8"):
        plot_policy(grid, np.zeros(4, int), moves=5)


def test_plot_path_goes_through_cell_centres():
    grid = load_map("cliff")
    cells = [(3, 0), (2, 0), (2, 1)]
    ax = plot_path(grid, cells, label="path")
    line = next(line for line in ax.lines if line.get_label() == "path")
    np.testing.assert_allclose(line.get_xdata(), [0.5, 0.5, 1.5])
    np.testing.assert_allclose(line.get_ydata(), [0.5, 1.5, 1.5])
    with pytest.raises(ValueError, match=r"expected a non-empty list of \(row, col\) pairs"):
        plot_path(grid, [])


def test_plot_sweep_errors():
    history = [10.0, 1.0, 0.1, 0.0]
    ax = plot_sweep_errors(history, theta=0.05)
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), [1, 2, 3, 4])
    np.testing.assert_array_equal(ax.lines[0].get_ydata()[:3], history[:3])
    assert ax.get_yscale() == "log"
