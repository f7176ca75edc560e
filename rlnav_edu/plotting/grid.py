"""Figures of grid maps: the map itself, a value function, a greedy policy, a path.

Everything is drawn in **world coordinates** (x to the right, y upwards, metres,
``extent = grid_map.extent``), so a grid-world figure and a robot trajectory on
the same map share axes. Cell ``(row, col)`` is drawn centred on
``grid_map.cell_to_world(row, col)``; row 0 is the top row.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from rlnav_edu.maps import OccupancyMap
from rlnav_edu.planning import greedy_policy
from rlnav_edu.worlds.grid import MOVES

__all__ = ["plot_map", "plot_path", "plot_policy", "plot_sweep_errors", "plot_values"]

_FREE = (0.97, 0.97, 0.97)
_OCCUPIED = (0.18, 0.18, 0.22)
_HAZARD = (0.85, 0.33, 0.28)
#: Maps with at most this many cells along a side get cell borders and value labels.
_SMALL = 30


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    return ax


def plot_map(grid_map: OccupancyMap, ax: Axes | None = None, *, show_start_goal: bool = True,
             show_hazards: bool = True, show_wind: bool = True, cell_lines: bool | None = None,
             title: str | None = None) -> Axes:
    """Draw an occupancy map: free cells light, occupied dark, hazards red.

    Parameters
    ----------
    grid_map : OccupancyMap
    ax : matplotlib Axes, optional (a new figure when None)
    show_start_goal : mark the start (circle, ``S``) and goal (star, ``G``) cells
    show_hazards : colour hazard cells (else drawn as free)
    show_wind : write each column's wind under the map when it has wind
    cell_lines : draw cell borders (default: when the map is at most 30 cells a side)
    title : axes title (default: the map's name)

    Returns
    -------
    Axes, with x and y in metres and equal aspect.
    """
    ax = _axes(ax)
    image = np.empty((*grid_map.shape, 3))
    image[:] = _FREE
    if show_hazards:
        image[grid_map.hazards] = _HAZARD
    image[grid_map.occupied] = _OCCUPIED
    x_min, x_max, y_min, y_max = grid_map.extent
    ax.imshow(image, extent=grid_map.extent, origin="upper", interpolation="nearest", zorder=0)
    resolution = grid_map.resolution
    if cell_lines is None:
        cell_lines = max(grid_map.shape) <= _SMALL
    if cell_lines:
        for x in np.linspace(x_min, x_max, grid_map.n_cols + 1):
            ax.axvline(x, color="0.75", linewidth=0.5, zorder=0.5)
        for y in np.linspace(y_min, y_max, grid_map.n_rows + 1):
            ax.axhline(y, color="0.75", linewidth=0.5, zorder=0.5)
    size = 12 if max(grid_map.shape) <= _SMALL else 9
    if show_start_goal:
        for cell, marker, colour, label in ((grid_map.start, "o", "tab:blue", "start"),
                                            (grid_map.goal, "*", "tab:green", "goal")):
            if cell is not None:
                x, y = grid_map.cell_to_world(*cell)
                ax.plot(x, y, marker=marker, color=colour, markersize=size, markeredgecolor="k",
                        linestyle="none", zorder=4, label=label)
    if show_wind and grid_map.wind is not None:
        for col, wind in enumerate(grid_map.wind):
            x, _ = grid_map.cell_to_world(0, col)
            ax.text(x, y_min - 0.45 * resolution, str(wind), ha="center", va="center", fontsize=8,
                    color="tab:blue")
        y_min -= 0.9 * resolution
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(y_min, y_max)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(grid_map.name if title is None else title)
    return ax


def _as_grid(grid_map: OccupancyMap, values, name: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.shape == (grid_map.n_rows * grid_map.n_cols,):
        values = values.reshape(grid_map.shape)
    if values.shape != grid_map.shape:
        raise ValueError(f"{name} has shape {values.shape}; expected ({grid_map.n_rows * grid_map.n_cols},) "
                         f"states or {grid_map.shape} cells for map {grid_map.name!r}")
    return values


def plot_values(grid_map: OccupancyMap, V, ax: Axes | None = None, *, cmap: str = "viridis",
                colorbar: bool = True, annotate: bool | None = None, fmt: str = "{:.0f}") -> Axes:
    """Draw the map with a state-value function as a heat map on its free cells.

    Occupied, hazard and goal cells are left uncoloured: they are absorbing
    states whose value is 0 by definition, not places the agent acts from.

    Parameters
    ----------
    grid_map : OccupancyMap
    V : array, shape (n_rows * n_cols,) (a GridWorld's state order) or (n_rows, n_cols)
    ax : Axes, optional
    cmap : matplotlib colour map name
    colorbar : add a colour bar labelled V(s)
    annotate : write each value in its cell (default: small maps only), formatted by ``fmt``

    Returns
    -------
    Axes
    """
    values = _as_grid(grid_map, V, "V")
    ax = plot_map(grid_map, ax)
    hidden = grid_map.occupied | grid_map.hazards
    if grid_map.goal is not None:
        hidden = hidden.copy()
        hidden[grid_map.goal] = True
    image = ax.imshow(np.ma.masked_where(hidden, values), extent=grid_map.extent, origin="upper",
                      interpolation="nearest", cmap=cmap, zorder=1)
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label="V(s)", shrink=0.8)
    if annotate is None:
        annotate = max(grid_map.shape) <= 16
    if annotate and (~hidden).any():
        low, high = values[~hidden].min(), values[~hidden].max()
        for row, col in np.argwhere(~hidden):
            x, y = grid_map.cell_to_world(row, col)
            bright = high > low and (values[row, col] - low) / (high - low) > 0.6
            ax.text(x, y, fmt.format(values[row, col]), ha="center", va="center", fontsize=7,
                    color="k" if bright else "w", zorder=2)
    return ax


def plot_policy(grid_map: OccupancyMap, policy_or_Q, ax: Axes | None = None, moves: int = 4, *,
                color: str = "k") -> Axes:
    """Draw a deterministic policy as one arrow per free, non-terminal cell.

    Parameters
    ----------
    grid_map : OccupancyMap
    policy_or_Q : int array, shape (n_states,) of actions, or Q array, shape (n_states, n_actions)
        A Q table is turned into its greedy policy (:func:`~rlnav_edu.planning.greedy_policy`,
        ties to the lowest index). Actions follow GridWorld: 0 up, 1 right, 2 down,
        3 left, 4-7 the diagonals.
    ax : Axes, optional (when None, the map is drawn first)
    moves : 4 or 8, the number of actions a policy may use

    Returns
    -------
    Axes
    """
    if moves not in (4, 8):
        raise ValueError(f"moves={moves!r}; expected 4 or 8")
    data = np.asarray(policy_or_Q)
    n_states = grid_map.n_rows * grid_map.n_cols
    if data.ndim == 2:
        if data.shape != (n_states, data.shape[1]) or data.shape[1] > moves:
            raise ValueError(f"Q has shape {data.shape}; expected ({n_states}, {moves}) for map "
                             f"{grid_map.name!r} with moves={moves}")
        policy = greedy_policy(data)
    else:
        policy = _as_grid(grid_map, data, "policy").reshape(-1)
        if np.any(policy != np.round(policy)) or policy.min() < 0 or policy.max() >= moves:
            raise ValueError(f"policy must hold integer actions in 0..{moves - 1}")
        policy = policy.astype(int)
    if ax is None:
        ax = plot_map(grid_map)
    skip = grid_map.occupied | grid_map.hazards
    if grid_map.goal is not None:
        skip = skip.copy()
        skip[grid_map.goal] = True
    rows, cols = np.nonzero(~skip)
    actions = policy.reshape(grid_map.shape)[rows, cols]
    directions = np.array(MOVES, float)[actions]
    length = 0.38 * grid_map.resolution
    dx = directions[:, 1] * length
    dy = -directions[:, 0] * length  # row grows downwards, y upwards
    x, y = grid_map.cell_to_world(rows, cols)
    ax.quiver(x - dx / 2, y - dy / 2, dx, dy, angles="xy", scale_units="xy", scale=1, color=color,
              width=0.004 if max(grid_map.shape) <= _SMALL else 0.002, zorder=3)
    return ax


def plot_path(grid_map: OccupancyMap, cells: Sequence[tuple[int, int]], ax: Axes | None = None, *,
              color: str = "tab:orange", linewidth: float = 2.0, label: str | None = None) -> Axes:
    """Draw a path of cells ``[(row, col), ...]`` as a line through the cell centres.

    Parameters
    ----------
    grid_map : OccupancyMap
    cells : sequence of (row, col), e.g. the path of :func:`~rlnav_edu.planning.astar`
    ax : Axes, optional (when None, the map is drawn first)

    Returns
    -------
    Axes
    """
    cells = np.asarray(cells, dtype=int)
    if cells.ndim != 2 or cells.shape[1] != 2 or len(cells) == 0:
        raise ValueError(f"cells has shape {cells.shape}; expected a non-empty list of (row, col) pairs")
    if ax is None:
        ax = plot_map(grid_map)
    x, y = grid_map.cell_to_world(cells[:, 0], cells[:, 1])
    ax.plot(x, y, color=color, linewidth=linewidth, label=label, zorder=3.5)
    return ax


def plot_sweep_errors(history: Sequence[float], ax: Axes | None = None, *, theta: float | None = None,
                      label: str | None = None) -> Axes:
    """Plot value iteration's sweep errors :math:`\\max_s |V_{k+1}(s) - V_k(s)|` on a log scale.

    Parameters
    ----------
    history : the list filled by ``value_iteration(..., history=history)``
    theta : draw the stopping threshold as a dashed line
    """
    history = np.asarray(history, dtype=float)
    ax = _axes(ax)
    sweeps = np.arange(1, len(history) + 1)
    ax.semilogy(sweeps, np.where(history > 0, history, np.nan), marker=".", label=label)
    if theta is not None:
        ax.axhline(theta, color="0.5", linestyle="--", linewidth=1, label="θ")
    ax.set_xlabel("sweep k")
    ax.set_ylabel(r"$\max_s |V_{k+1}(s) - V_k(s)|$")
    return ax
