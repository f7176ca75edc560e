"""Navigation figures draw the poses, rays and errors they are handed, in world coordinates."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes

import rlnav_edu  # noqa: F401
from rlnav_edu.maps import load_map
from rlnav_edu.plotting import (
    plot_drift,
    plot_scan_on_map,
    plot_scan_polar,
    plot_trajectories,
    plot_trajectory,
)


def test_plot_trajectory_draws_the_path_goal_and_end():
    room = load_map("room")
    poses = np.array([[1.0, 1.0, 0.0], [1.5, 1.2, 0.5], [2.0, 2.0, 1.0]])
    ax = plot_trajectory(room, poses, goal=(4.0, 4.0), goal_tolerance=0.2, radius=0.1, collided=True)
    assert isinstance(ax, Axes)
    assert tuple(ax.images[0].get_extent()) == room.extent          # the map underneath
    path = ax.lines[0]
    np.testing.assert_array_equal(path.get_xdata(), poses[:, 0])
    np.testing.assert_array_equal(path.get_ydata(), poses[:, 1])
    crosses = [line for line in ax.lines if line.get_marker() == "x"]
    assert crosses and crosses[0].get_xdata()[0] == 2.0               # collision marked at the end
    stars = [line for line in ax.lines if line.get_marker() == "*"]
    assert stars[0].get_xdata()[0] == 4.0 and stars[0].get_ydata()[0] == 4.0
    assert len(ax.patches) == 2                                       # robot disk, goal circle
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        plot_trajectory(None, np.zeros((3, 4)))


def test_plot_trajectories_counts_outcomes_in_the_legend():
    runs = [np.array([[0.0, 0.0], [1.0, 1.0]])] * 3
    ax = plot_trajectories(None, runs, outcomes=["success", "collision", "timeout"],
                           goals=[(1, 1)] * 3)
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == ["success (1)", "collision (1)", "timeout (1)"]


def test_plot_scan_on_map_ends_rays_at_the_ranges():
    pose = (1.0, 2.0, math.pi / 2)
    angles = np.array([0.0, math.pi / 2])
    ranges = np.array([1.0, 3.5])
    ax = plot_scan_on_map(None, pose, ranges, angles, max_range=3.5)
    first, second = ax.lines[0], ax.lines[1]
    assert first.get_xdata()[1] == pytest.approx(1.0) and first.get_ydata()[1] == pytest.approx(3.0)
    assert second.get_xdata()[1] == pytest.approx(-2.5) and second.get_ydata()[1] == pytest.approx(2.0)
    assert first.get_alpha() > second.get_alpha()                     # max-range beam drawn faint
    with pytest.raises(ValueError, match="same shape"):
        plot_scan_on_map(None, pose, ranges, angles[:1])


def test_plot_scan_polar_needs_a_polar_axes():
    ax = plot_scan_polar(np.array([1.0, 2.0, 3.0]), np.array([0.5, -0.5, 0.0]), max_range=4.0)
    assert ax.name == "polar"
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), [2.0, 3.0, 1.0, 2.0])  # sorted by angle
    _, flat = plt.subplots()
    with pytest.raises(ValueError, match="polar Axes"):
        plot_scan_polar([1.0], [0.0], flat)


def test_plot_drift_is_log_log():
    ax = plot_drift([1.0, 0.1], {"Euler": [0.1, 0.01], "exact": [0.0, 1e-16]})
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert [line.get_label() for line in ax.lines] == ["Euler", "exact"]
    with pytest.raises(ValueError, match="expected"):
        plot_drift([1.0, 0.1], {"bad": [1.0]})
