"""Figures of how the LiDAR computes a range: the traversal's cells and the boundary segments.

They draw what :func:`rlnav_edu.lidar.beam_cells` and
:func:`rlnav_edu.lidar.boundary_segments` return, on top of
:func:`~rlnav_edu.plotting.grid.plot_map`, in world coordinates (x right, y up,
metres). Scans, trajectories and the Euler-vs-exact drift are drawn by
:mod:`rlnav_edu.plotting.nav` (``plot_scan_on_map``, ``plot_scan_polar``, ``plot_drift``).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.patches import Rectangle

from rlnav_edu.maps import OccupancyMap
from rlnav_edu.plotting.grid import plot_map

__all__ = ["plot_beam_cells", "plot_boundary_segments"]


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    return ax


def plot_beam_cells(grid_map: OccupancyMap, pose, angle: float, rows, cols, distances,
                    ax: Axes | None = None, *, hit: bool = True) -> Axes:
    """One beam and the cells the Amanatides & Woo traversal visits along it.

    Parameters
    ----------
    grid_map : OccupancyMap
    pose : (x, y, θ)
        Sensor pose [m, m, rad].
    angle : float
        Beam angle [rad] relative to θ.
    rows, cols, distances : array_like, shape (k,)
        From :func:`rlnav_edu.lidar.beam_cells`: visited cells (map indices) and the
        distance [m] at which each is entered.
    hit : bool
        Whether the last cell is the blocked one the beam stops in (drawn red); pass
        False when the walk ended at ``max_range``. The beam is drawn up to
        ``distances[-1]``, where it enters the last cell (its range, when it hits).

    Returns
    -------
    Axes
    """
    ax = plot_map(grid_map, _axes(ax), show_start_goal=False, cell_lines=True)
    rows, cols, distances = (np.asarray(a) for a in (rows, cols, distances))
    if not (rows.shape == cols.shape == distances.shape) or rows.ndim != 1 or rows.size == 0:
        raise ValueError(f"rows, cols and distances must be equal-length 1-D arrays; got shapes "
                         f"{rows.shape}, {cols.shape}, {distances.shape}")
    x, y, theta = (float(v) for v in pose)
    h = grid_map.resolution
    for index, (row, col) in enumerate(zip(rows, cols)):
        cx, cy = grid_map.cell_to_world(row, col)
        last = index == len(rows) - 1
        colour = "tab:red" if (hit and last) else "tab:blue"
        ax.add_patch(Rectangle((cx - h / 2, cy - h / 2), h, h, facecolor=colour, alpha=0.35,
                               edgecolor=colour, zorder=2))
    direction = np.array([np.cos(theta + angle), np.sin(theta + angle)])
    end = np.array([x, y]) + distances[-1] * direction
    ax.plot([x, end[0]], [y, end[1]], "-", color="tab:red", linewidth=1.5, zorder=4, label="beam")
    crossings = np.array([x, y]) + distances[1:, None] * direction
    ax.plot(crossings[:, 0], crossings[:, 1], "o", color="black", markersize=3, zorder=5,
            label="cell-boundary crossings")
    ax.plot([x], [y], "o", color="tab:blue", markersize=6, zorder=5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_boundary_segments(grid_map: OccupancyMap, endpoints, normals, ax: Axes | None = None, *,
                           sensor=None) -> Axes:
    """The free/occupied boundary segments a scan intersects; those facing ``sensor`` highlighted.

    Parameters
    ----------
    grid_map : OccupancyMap
    endpoints : array_like, shape (n, 2, 2)
        Segment ends [m], from :func:`rlnav_edu.lidar.boundary_segments`.
    normals : array_like, shape (n, 2)
        Unit normals from the free into the occupied side.
    sensor : (x, y) or (x, y, θ), optional
        Sensor position [m]: segments whose free side it is on (``normal · (start − p) > 0``)
        are drawn solid, the others dashed and faint.

    Returns
    -------
    Axes
    """
    ax = plot_map(grid_map, _axes(ax), show_start_goal=False)
    endpoints = np.asarray(endpoints, dtype=float)
    normals = np.asarray(normals, dtype=float)
    if endpoints.ndim != 3 or endpoints.shape[1:] != (2, 2) or normals.shape != (len(endpoints), 2):
        raise ValueError(f"endpoints must have shape (n, 2, 2) and normals (n, 2); got {endpoints.shape} "
                         f"and {normals.shape}")
    if sensor is None:
        facing = np.ones(len(endpoints), bool)
    else:
        p = np.asarray(sensor, dtype=float)[:2]
        facing = np.einsum("ij,ij->i", normals, endpoints[:, 0] - p) > 0
        ax.plot([p[0]], [p[1]], "o", color="tab:blue", markersize=7, zorder=5)
    ax.add_collection(LineCollection(endpoints[facing], colors="tab:orange", linewidths=2.5, zorder=3,
                                     label="facing the sensor" if sensor is not None else "segments"))
    if (~facing).any():
        ax.add_collection(LineCollection(endpoints[~facing], colors="tab:gray", linewidths=1.5,
                                         linestyles="dashed", alpha=0.7, zorder=3, label="facing away"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax
