"""Learning curves: smoothed per-episode results with a confidence band across seeds.

A single run's returns are noisy; S2 smooths ("filters") its reward curve before
reading it. Here each seed's curve is smoothed with a trailing moving average,
then the mean across seeds is drawn with a Student-t confidence band, so the
width of the band says how much the seeds disagree (Henderson et al. 2018).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rlnav_edu.stats import student_t_ppf

__all__ = ["moving_average", "plot_learning_curves", "plot_summary"]


def moving_average(values, window: int) -> np.ndarray:
    """Trailing moving average; the first ``window - 1`` points average what exists so far.

    .. math::  \\bar x_t = \\frac{1}{\\min(t + 1, w)} \\sum_{k=\\max(0, t-w+1)}^{t} x_k

    Parameters
    ----------
    values : array_like, shape (n,)
    window : int
        w >= 1 (1 returns the values unchanged).

    Returns
    -------
    ndarray, shape (n,)
    """
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
        raise ValueError(f"smoothing window must be a positive integer, got {window!r}")
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"moving_average expects a 1-D array, got shape {x.shape}")
    cumulative = np.concatenate([[0.0], np.cumsum(x)])
    index = np.arange(1, x.size + 1)
    low = np.maximum(index - window, 0)
    return (cumulative[index] - cumulative[low]) / (index - low)


def plot_learning_curves(frame: pd.DataFrame, y: str = "return", *, x: str = "episode", hue: str = "algo",
                         window: int = 10, confidence: float = 0.95, ax=None, label: str | None = None,
                         ylim: tuple[float, float] | None = None, title: str | None = None):
    """Draw one smoothed mean curve per ``hue`` group with a t confidence band across seeds.

    Parameters
    ----------
    frame : pandas.DataFrame
        Tidy results (``train`` or ``compare`` output): columns ``x``, ``y``,
        ``seed`` and, optionally, ``hue``.
    y, x : str
        Columns to plot (default return against episode).
    hue : str
        Column separating the curves (default ``"algo"``); a frame without it is one curve.
    window : int
        Moving-average window applied to each seed's curve before averaging.
    confidence : float
        Coverage of the band, :math:`\\bar y \\pm t_{n-1}\\, s/\\sqrt n` over the n seeds
        (no band with one seed).
    ax : matplotlib.axes.Axes, optional
    label : str, optional
        Legend label when the frame has no ``hue`` column.
    ylim, title : optional
        Axis limits and title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    for column in (x, y):
        if column not in frame.columns:
            raise ValueError(f"plot_learning_curves: frame has no column {column!r}; columns are "
                             f"{', '.join(map(str, frame.columns))}")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    groups = frame.groupby(hue, sort=False) if hue in frame.columns else [(label, frame)]
    seed_column = "seed" if "seed" in frame.columns else None
    for name, group in groups:
        if seed_column is None or group[seed_column].isna().all():
            table = group.set_index(x)[[y]].astype(float)
        else:
            table = group.pivot_table(index=x, columns=seed_column, values=y, aggfunc="mean").astype(float)
        table = table.sort_index()
        smoothed = np.column_stack([moving_average(table[column].to_numpy(), window)
                                    for column in table.columns])
        xs = table.index.to_numpy()
        n = np.sum(~np.isnan(smoothed), axis=1)
        mean = np.nanmean(smoothed, axis=1)
        (line,) = ax.plot(xs, mean, label=None if name is None else str(name), linewidth=1.5)
        seeds = smoothed.shape[1]
        if seeds > 1:
            spread = np.nanstd(smoothed, axis=1, ddof=1)
            factor = student_t_ppf(0.5 + confidence / 2.0, seeds - 1)
            half = factor * spread / np.sqrt(np.maximum(n, 1))
            ax.fill_between(xs, mean - half, mean + half, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set_xlabel(x)
    caption = f"{y} (moving average over {window})" if window > 1 else y
    ax.set_ylabel(caption)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title is not None:
        ax.set_title(title)
    seeds_note = ""
    if seed_column is not None:
        counts = frame.groupby(hue)[seed_column].nunique() if hue in frame.columns else None
        if counts is not None and counts.max() > 1:
            seeds_note = f"; band: {confidence:.0%} CI over {int(counts.max())} seeds"
    if ax.get_legend_handles_labels()[0] and any(ax.get_legend_handles_labels()[1]):
        ax.legend(title=(hue if hue in frame.columns else None), fontsize="small")
    if seeds_note:
        ax.annotate(seeds_note.removeprefix("; "), xy=(1.0, -0.14), xycoords="axes fraction",
                    ha="right", fontsize="x-small", color="0.4")
    ax.grid(True, alpha=0.3)
    return ax


def plot_summary(summary: pd.DataFrame, ax=None, metric: str = "return"):
    """Bar chart of ``<metric>_mean`` per algorithm with its CI as error bars (``compare``'s summary)."""
    import matplotlib.pyplot as plt

    mean_col, low_col, high_col = f"{metric}_mean", f"{metric}_ci_low", f"{metric}_ci_high"
    if mean_col not in summary.columns:
        raise ValueError(f"plot_summary: summary has no column {mean_col!r}")
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4))
    means = summary[mean_col].to_numpy(dtype=float)
    low = summary.get(low_col, pd.Series(means)).to_numpy(dtype=float)
    high = summary.get(high_col, pd.Series(means)).to_numpy(dtype=float)
    finite = np.isfinite(low) & np.isfinite(high)
    errors = np.where(finite, [means - low, high - means], 0.0)
    positions = np.arange(len(summary))
    ax.bar(positions, means, yerr=errors, capsize=4, color=[f"C{i}" for i in positions])
    ax.set_xticks(positions, [str(name) for name in summary["algo"]])
    ax.set_ylabel(f"mean {metric} per seed" + ("" if finite.all() else " (one seed: no CI)"))
    ax.grid(True, axis="y", alpha=0.3)
    return ax
