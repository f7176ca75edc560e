"""Continuous-pose navigation figures: trajectories, LiDAR scans, odometry drift.

Each function draws arrays it is handed (poses, ranges, errors) on a matplotlib
``Axes`` and returns it; the map underneath is :func:`rlnav_edu.plotting.grid.plot_map`,
so every figure is in world coordinates (x right, y up, metres).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle

from rlnav_edu.maps import OccupancyMap
from rlnav_edu.plotting.grid import plot_map

__all__ = ["plot_drift", "plot_scan_on_map", "plot_scan_polar", "plot_trajectories", "plot_trajectory"]


def _poses(poses, name: str = "poses") -> np.ndarray:
    array = np.asarray(poses, dtype=float)
    if array.ndim != 2 or array.shape[1] not in (2, 3) or array.shape[0] == 0:
        raise ValueError(f"{name} must have shape (n, 3) of (x, y, θ) or (n, 2) of (x, y), "
                         f"got {array.shape}")
    return array


def plot_trajectory(grid_map: OccupancyMap | None, poses, ax: Axes | None = None, *, goal=None,
                    goal_tolerance: float | None = None, radius: float | None = None,
                    collided: bool = False, color: str = "tab:blue", label: str | None = None,
                    arrows: int = 8) -> Axes:
    """One robot trajectory on the map (S1 draws its evaluation runs like this).

    Parameters
    ----------
    grid_map : OccupancyMap or None
        Drawn underneath with :func:`plot_map` (None: just the path).
    poses : array_like, shape (n, 3) or (n, 2)
        ``(x [m], y [m], θ [rad])`` per step, e.g. the ``info["pose"]`` of an episode.
    goal : (x, y), optional
        Goal position [m], drawn as a star with its ``goal_tolerance`` circle.
    radius : float, optional
        Footprint radius [m]: the robot disk is drawn at the last pose.
    collided : bool
        Mark the end with a red cross (the episode ended in a collision).
    arrows : int
        Number of heading arrows along the path (when θ is given).

    Returns
    -------
    Axes
    """
    poses = _poses(poses)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    if grid_map is not None:
        plot_map(grid_map, ax, show_start_goal=False)
    ax.plot(poses[:, 0], poses[:, 1], "-", color=color, linewidth=1.6, label=label, zorder=3)
    ax.plot(poses[0, 0], poses[0, 1], "o", color=color, markeredgecolor="k", markersize=7, zorder=4)
    if poses.shape[1] == 3 and arrows > 0 and len(poses) > 1:
        index = np.unique(np.linspace(0, len(poses) - 1, arrows).astype(int))
        length = 0.04 * max(np.ptp(poses[:, 0]) + np.ptp(poses[:, 1]), 1.0)
        ax.quiver(poses[index, 0], poses[index, 1], length * np.cos(poses[index, 2]),
                  length * np.sin(poses[index, 2]), color=color, angles="xy", scale_units="xy",
                  scale=1, width=0.004, zorder=4)
    if radius is not None:
        ax.add_patch(Circle(tuple(poses[-1, :2]), radius, facecolor=color, alpha=0.35,
                            edgecolor=color, zorder=4))
    if collided:
        ax.plot(poses[-1, 0], poses[-1, 1], "x", color="tab:red", markersize=11, markeredgewidth=2.5,
                zorder=5)
    if goal is not None:
        gx, gy = np.asarray(goal, dtype=float)[:2]
        ax.plot(gx, gy, "*", color="tab:green", markersize=14, markeredgecolor="k", zorder=5)
        if goal_tolerance is not None:
            ax.add_patch(Circle((gx, gy), goal_tolerance, fill=False, edgecolor="tab:green",
                                linestyle="--", zorder=4))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_trajectories(grid_map: OccupancyMap | None, trajectories, ax: Axes | None = None, *,
                      goals=None, outcomes=None, goal_tolerance: float | None = None) -> Axes:
    """Many trajectories on one map, coloured by outcome.

    Parameters
    ----------
    trajectories : sequence of arrays, each (n_i, 3) or (n_i, 2)
    goals : sequence of (x, y), optional
        One goal per trajectory.
    outcomes : sequence of str, optional
        ``"success"`` (green), ``"collision"`` (red, crossed) or anything else
        (grey, e.g. ``"timeout"``), one per trajectory.

    Returns
    -------
    Axes
    """
    trajectories = list(trajectories)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    if grid_map is not None:
        plot_map(grid_map, ax, show_start_goal=False)
    colours = {"success": "tab:green", "collision": "tab:red"}
    for k, poses in enumerate(trajectories):
        outcome = None if outcomes is None else outcomes[k]
        plot_trajectory(None, poses, ax, goal=None if goals is None else goals[k],
                        goal_tolerance=goal_tolerance, collided=outcome == "collision",
                        color=colours.get(outcome, "tab:blue" if outcomes is None else "0.45"),
                        arrows=0)
    if outcomes is not None:
        names = list(dict.fromkeys(outcomes))
        for outcome in sorted(names, key=lambda o: (o not in colours, list(colours).index(o)
                                                     if o in colours else 0, str(o))):
            ax.plot([], [], "-", color=colours.get(outcome, "0.45"),
                    label=f"{outcome} ({sum(1 for o in outcomes if o == outcome)})")
        ax.legend(loc="upper right", fontsize=8)
    return ax


def plot_scan_on_map(grid_map: OccupancyMap | None, pose, ranges, angles, ax: Axes | None = None, *,
                     max_range: float | None = None, radius: float | None = None) -> Axes:
    """A LiDAR scan drawn in the world: one ray per beam from the sensor pose to its range.

    Beams that read ``max_range`` (nothing hit) are drawn faint; hits get a dot.

    Parameters
    ----------
    pose : (x, y, θ)
        Sensor pose [m, m, rad].
    ranges : array_like, shape (n,)
        Ranges [m].
    angles : array_like, shape (n,)
        Beam angles [rad] relative to the heading (``Lidar.angles``).
    """
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    angles = np.asarray(angles, dtype=float).reshape(-1)
    if ranges.shape != angles.shape:
        raise ValueError(f"ranges {ranges.shape} and angles {angles.shape} must have the same shape")
    x, y, theta = np.asarray(pose, dtype=float)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    if grid_map is not None:
        plot_map(grid_map, ax, show_start_goal=False)
    ends = np.column_stack([x + ranges * np.cos(theta + angles), y + ranges * np.sin(theta + angles)])
    hit = np.ones(ranges.shape, bool) if max_range is None else ranges < max_range
    for (ex, ey), is_hit in zip(ends, hit):
        ax.plot([x, ex], [y, ey], "-", color="tab:red", alpha=0.6 if is_hit else 0.2, linewidth=0.8,
                zorder=3)
    ax.plot(ends[hit, 0], ends[hit, 1], ".", color="tab:red", markersize=5, zorder=4)
    if radius is not None:
        ax.add_patch(Circle((x, y), radius, facecolor="tab:blue", alpha=0.5, zorder=4))
    ax.annotate("", (x + 0.3 * np.cos(theta), y + 0.3 * np.sin(theta)), (x, y),
                arrowprops={"arrowstyle": "->", "color": "tab:blue", "linewidth": 2}, zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_scan_polar(ranges, angles, ax: Axes | None = None, *, max_range: float | None = None,
                    label: str | None = None, **style) -> Axes:
    """A LiDAR scan in the robot's frame: range [m] against beam angle (0 = ahead, CCW positive).

    ``ax`` must be a polar Axes (``plt.subplot(projection="polar")``); one is made when None.
    """
    ranges = np.asarray(ranges, dtype=float).reshape(-1)
    angles = np.asarray(angles, dtype=float).reshape(-1)
    if ranges.shape != angles.shape:
        raise ValueError(f"ranges {ranges.shape} and angles {angles.shape} must have the same shape")
    if ax is None:
        _, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(4.5, 4.5))
    if getattr(ax, "name", "") != "polar":
        raise ValueError("plot_scan_polar needs a polar Axes: plt.subplot(projection='polar')")
    order = np.argsort(angles)
    style = {"marker": ".", "linewidth": 1.0, **style}
    ax.plot(np.append(angles[order], angles[order][0]), np.append(ranges[order], ranges[order][0]),
            label=label, **style)
    ax.set_theta_zero_location("N")  # straight ahead points up
    if max_range is not None:
        ax.set_rmax(max_range)
    return ax


def plot_drift(dts, errors: dict, ax: Axes | None = None, *, ylabel: str = "position error [m]") -> Axes:
    """Odometry error against step size on log-log axes (e.g. Euler vs exact arc).

    Parameters
    ----------
    dts : array_like, shape (k,)
        Step sizes Δt [s].
    errors : dict of str -> array_like, shape (k,)
        One curve per model, e.g. ``{"Euler": ..., "exact arc": ...}``; zeros are
        drawn at the bottom of the axes.
    """
    dts = np.asarray(dts, dtype=float)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.5))
    for name, values in errors.items():
        values = np.asarray(values, dtype=float)
        if values.shape != dts.shape:
            raise ValueError(f"errors[{name!r}] has shape {values.shape}; expected {dts.shape} like dts")
        ax.loglog(dts, np.maximum(values, 1e-17), "o-", label=name)
    ax.set_xlabel("Δt [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return ax
