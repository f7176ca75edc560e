"""Action-selection policies on a vector of action values, with random tie-breaking.

Every function takes the action values of ONE state, ``values`` with shape
``(n_actions,)`` (a row ``Q[s]`` of a table, or ``w @ phi`` of a linear agent),
and a ``numpy.random.Generator``; nothing here keeps state.

Ties are broken uniformly at random: on a zero table ``argmax`` must not always
return action 0, or an agent that has not learned anything yet walks into the
first wall forever (Sutton & Barto 2018, §2.2 and the book's own code).

Random-number order (the contract linear and tabular agents share, so that
linear SARSA on one-hot features reproduces tabular SARSA draw for draw):

* :func:`argmax_random` draws ``rng.integers(k)`` only when ``k > 1`` actions tie;
* :func:`epsilon_greedy` always draws one ``rng.random()`` first; below ``epsilon``
  it then draws ``rng.integers(n_actions)``, otherwise it calls ``argmax_random``;
* :func:`softmax` draws one ``rng.random()``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "argmax_random",
    "epsilon_greedy",
    "epsilon_greedy_probabilities",
    "greedy_probabilities",
    "softmax",
    "softmax_probabilities",
]


def _as_row(values) -> list[float]:
    if isinstance(values, np.ndarray):
        if values.ndim != 1:
            raise ValueError(f"action values must be a 1-D array of shape (n_actions,), got shape "
                             f"{values.shape}")
        row = values.tolist()
    else:
        row = [float(v) for v in values]
    if not row:
        raise ValueError("action values are empty; expected at least one action")
    total = sum(row)
    if total != total and any(math.isnan(v) for v in row):
        raise ValueError(f"action values contain NaN: {row} (has the learner diverged?)")
    return row


def argmax_random(values, rng: np.random.Generator) -> int:
    """Index of the largest value, ties broken uniformly at random.

    .. math::  a^* \\sim \\mathrm{Uniform}\\{a : Q(s, a) = \\max_b Q(s, b)\\}

    Parameters
    ----------
    values : array_like, shape (n_actions,)
        Action values of one state.
    rng : numpy.random.Generator
        Used only when several actions tie (one ``rng.integers(k)`` draw).

    Returns
    -------
    int
        The chosen action.
    """
    row = _as_row(values)
    best = max(row)
    count = row.count(best)
    if count == 1:
        return row.index(best)
    k = int(rng.integers(count))
    index = -1
    for _ in range(k + 1):
        index = row.index(best, index + 1)
    return index


def epsilon_greedy(values, epsilon: float, rng: np.random.Generator) -> int:
    """ε-greedy action: uniformly random with probability ε, else greedy (random ties).

    The random action is drawn from ALL actions, the greedy one included, so

    .. math::

        \\pi(a \\mid s) = \\frac{\\varepsilon}{|\\mathcal A|}
            + (1 - \\varepsilon)\\,\\frac{[a \\in \\mathcal A^*]}{|\\mathcal A^*|},
        \\qquad \\mathcal A^* = \\arg\\max_b Q(s, b)

    (Sutton & Barto 2018, §2.2 and §5.4).

    Parameters
    ----------
    values : array_like, shape (n_actions,)
    epsilon : float
        Exploration probability in [0, 1].
    rng : numpy.random.Generator
        One ``rng.random()`` draw, then ``rng.integers(n_actions)`` (explore) or
        the tie-break draw of :func:`argmax_random` (exploit).
    """
    if rng.random() < epsilon:
        return int(rng.integers(len(values)))
    return argmax_random(values, rng)


def greedy_probabilities(values) -> np.ndarray:
    """The greedy policy with random tie-breaking as probabilities, shape (n_actions,)."""
    values = np.asarray(values, dtype=float)
    best = values == values.max()
    return best / best.sum()


def epsilon_greedy_probabilities(values, epsilon: float) -> np.ndarray:
    """``π(·|s)`` of :func:`epsilon_greedy` (the formula in its docstring), shape (n_actions,).

    Expected SARSA averages its target over exactly these probabilities.
    """
    values = np.asarray(values, dtype=float)
    return epsilon / values.size + (1.0 - epsilon) * greedy_probabilities(values)


def softmax_probabilities(values, temperature: float = 1.0) -> np.ndarray:
    """Boltzmann (Gibbs) probabilities, shape (n_actions,).

    .. math::  \\pi(a \\mid s) = \\frac{e^{Q(s,a)/\\tau}}{\\sum_b e^{Q(s,b)/\\tau}}

    (Sutton & Barto 2018, eq. 2.11 with preferences :math:`H = Q/\\tau`). Computed
    stably by subtracting the maximum first.

    Parameters
    ----------
    values : array_like, shape (n_actions,)
    temperature : float
        τ > 0. Large τ: nearly uniform; τ → 0: greedy.
    """
    if not temperature > 0:
        raise ValueError(f"softmax temperature must be > 0, got {temperature}")
    values = np.asarray(values, dtype=float)
    z = (values - values.max()) / temperature
    weights = np.exp(z)
    return weights / weights.sum()


def softmax(values, temperature: float, rng: np.random.Generator) -> int:
    """Sample an action from :func:`softmax_probabilities` (one ``rng.random()`` draw)."""
    probabilities = softmax_probabilities(values, temperature)
    cumulative = np.cumsum(probabilities)
    action = int(np.searchsorted(cumulative, rng.random() * cumulative[-1], side="right"))
    return min(action, probabilities.size - 1)
