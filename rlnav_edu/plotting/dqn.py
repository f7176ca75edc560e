"""Figures for deep Q-learning: greedy checks during training and value over-estimation.

Both take tidy frames the caller measured (one row per check) and draw them;
nothing here trains or evaluates an agent.
"""

from __future__ import annotations

import pandas as pd

__all__ = ["plot_checks", "plot_value_estimates"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 3.8))
    return ax


def _require(frame: pd.DataFrame, columns, function: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{function}: frame lacks column(s) {missing}; it has {list(frame.columns)}")


def plot_checks(frame: pd.DataFrame, *, x: str = "steps", y: str = "eval_return", hue: str = "seed",
                threshold: float | None = 475.0, ax=None, title: str | None = None):
    """Greedy evaluation results at training checkpoints, one line per ``hue`` value (e.g. seed).

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per check: columns ``x`` (environment steps so far), ``y`` (mean greedy
        return at that check) and ``hue``.
    threshold : float or None
        A horizontal "solved" line (CartPole-v1: 475); None draws none.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    _require(frame, [x, y, hue], "plot_checks")
    ax = _axes(ax)
    for key, group in frame.groupby(hue, sort=True):
        group = group.sort_values(x)
        ax.plot(group[x], group[y], marker="o", markersize=3, linewidth=1.2, label=f"{hue} {key}")
    if threshold is not None:
        ax.axhline(threshold, color="black", linestyle=":", linewidth=1, label=f"solved ({threshold:g})")
    ax.set_xlabel("environment steps" if x == "steps" else x)
    ax.set_ylabel("greedy return (mean)" if y == "eval_return" else y)
    if title:
        ax.set_title(title)
    ax.legend(fontsize="x-small", ncol=2)
    return ax


def plot_value_estimates(frame: pd.DataFrame, *, x: str = "steps", hue: str = "algo", ax=None,
                         title: str | None = None):
    r"""Predicted value vs the discounted return actually obtained, per algorithm (van Hasselt et al. 2016).

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per check and algorithm: columns ``x``, ``hue``, ``predicted``
        (mean of :math:`\max_a Q(s_0, a)` over evaluation start states) and ``measured``
        (mean discounted return :math:`\sum_t \gamma^t r_{t+1}` of the greedy policy from them).
        A column ``seed`` is averaged over.

    Returns
    -------
    matplotlib Axes
        Solid lines: predicted; dashed lines of the same colour: measured.
    """
    _require(frame, [x, hue, "predicted", "measured"], "plot_value_estimates")
    ax = _axes(ax)
    means = frame.groupby([hue, x], sort=True)[["predicted", "measured"]].mean().reset_index()
    for key, group in means.groupby(hue, sort=True):
        (line,) = ax.plot(group[x], group["predicted"], linewidth=1.6, label=f"{key}: predicted max Q")
        ax.plot(group[x], group["measured"], linestyle="--", color=line.get_color(), linewidth=1.2,
                label=f"{key}: measured return")
    ax.set_xlabel("environment steps" if x == "steps" else x)
    ax.set_ylabel("discounted value")
    if title:
        ax.set_title(title)
    ax.legend(fontsize="x-small")
    return ax
