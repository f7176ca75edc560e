"""Figures for linear function approximation: tilings over a 2-D box, a cost-to-go surface.

Every function draws the data it is handed and returns the matplotlib Axes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_cost_to_go", "plot_tilings"]


def plot_tilings(coder, point=None, *, dims: tuple[int, int] = (0, 1), tilings=None, ax=None,
                 labels: tuple[str, str] | None = None, title: str | None = None):
    """Draw the grids of a tile coder's tilings over two of its dimensions.

    Tiling :math:`t` is the grid of tiles of width :math:`w_i = (\\text{high}_i -
    \\text{low}_i)/T` displaced by :math:`-b_{t,i} w_i / n` (see
    :class:`rlnav_edu.features.TileCoder`); each tiling gets its own colour. With
    ``point``, the tile of every tiling that contains it is shaded: those are the
    ``n_tilings`` active features, and where they overlap is the region of points that
    share all of them.

    Parameters
    ----------
    coder : TileCoder
    point : array_like, shape (d,), optional
        An observation whose active tiles are shaded (dimensions other than ``dims``
        are taken from it as well).
    dims : (int, int)
        The two dimensions drawn on x and y.
    tilings : sequence of int, optional
        Which tilings to draw (default all).
    ax : matplotlib Axes, optional
    labels : (str, str), optional
        Axis labels (default ``"x[i]"``).
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    i, j = dims
    if not (0 <= i < coder.n_dims and 0 <= j < coder.n_dims and i != j):
        raise ValueError(f"dims must name two different dimensions of the {coder.n_dims}-D coder, got {dims}")
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 5))
    n, T = coder.n_tilings, coder.tiles_per_dim
    chosen = list(range(n)) if tilings is None else [int(t) for t in tilings]
    colours = plt.get_cmap("tab10")(np.arange(len(chosen)) % 10)
    low, high = coder.low, coder.high
    width = (high - low) / T
    coords = coder.coordinates(np.asarray(point, dtype=float)[None, :])[0] if point is not None else None
    for colour, t in zip(colours, chosen):
        shift = coder.offsets[t] / n
        x0, y0 = low[i] - shift[i] * width[i], low[j] - shift[j] * width[j]
        xs = x0 + np.arange(T + 2) * width[i]
        ys = y0 + np.arange(T + 2) * width[j]
        ax.vlines(xs, ys[0], ys[-1], colors=[colour], linewidth=0.8, alpha=0.7)
        ax.hlines(ys, xs[0], xs[-1], colors=[colour], linewidth=0.8, alpha=0.7,
                  label=f"tiling {t} (offset {coder.offsets[t, i]}, {coder.offsets[t, j]})/{n}")
        if coords is not None:
            ci, cj = coords[t, i], coords[t, j]
            ax.add_patch(Rectangle((x0 + ci * width[i], y0 + cj * width[j]), width[i], width[j],
                                   facecolor=colour, alpha=0.18, edgecolor=colour, linewidth=1.5))
    ax.add_patch(Rectangle((low[i], low[j]), high[i] - low[i], high[j] - low[j], fill=False,
                           edgecolor="black", linewidth=1.8))
    if point is not None:
        ax.plot([point[i]], [point[j]], marker="*", color="black", markersize=12, zorder=5)
    pad_x, pad_y = 1.1 * width[i], 1.1 * width[j]
    ax.set_xlim(low[i] - pad_x, high[i] + pad_x)
    ax.set_ylim(low[j] - pad_y, high[j] + pad_y)
    xlabel, ylabel = labels if labels is not None else (f"x[{i}]", f"x[{j}]")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if len(chosen) <= 8:
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_title(title if title is not None else f"{len(chosen)} of {n} tilings, {T} x {T} tiles")
    return ax


def plot_cost_to_go(x, y, cost, *, ax=None, labels: tuple[str, str] = ("position", "velocity"),
                    title: str | None = None, cmap: str = "viridis"):
    """A 3-D surface of the cost-to-go :math:`-\\max_a \\hat q(s, a, \\mathbf w)` on a grid.

    Sutton & Barto (2018) Figure 10.1 draws it for Mountain Car after 1, 12, 104, 1000 and
    9000 episodes of semi-gradient SARSA.

    Parameters
    ----------
    x, y : array_like, shape (n_x,) and (n_y,)
        Grid coordinates (e.g. position [m] and velocity [m/s]).
    cost : array_like, shape (n_y, n_x)
        Cost-to-go at ``(x[k], y[l])`` in ``cost[l, k]`` (``numpy.meshgrid`` order).
    ax : a 3-D matplotlib Axes, optional
        Made with ``projection="3d"`` if not given.
    labels : (str, str)
    title : str, optional
    cmap : str

    Returns
    -------
    mpl_toolkits.mplot3d.axes3d.Axes3D
    """
    import matplotlib.pyplot as plt

    x, y, cost = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(cost, dtype=float)
    if cost.shape != (y.size, x.size):
        raise ValueError(f"cost must have shape (len(y), len(x)) = {(y.size, x.size)}, got {cost.shape}")
    if ax is None:
        figure = plt.figure(figsize=(6, 4.5))
        ax = figure.add_subplot(projection="3d")
    grid_x, grid_y = np.meshgrid(x, y)
    ax.plot_surface(grid_x, grid_y, cost, cmap=cmap, linewidth=0, antialiased=True)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_zlabel("cost-to-go")
    if title is not None:
        ax.set_title(title)
    return ax
