r"""Regression losses for Q-learning, each returning (mean loss, gradient).

Both take the predictions ``pred`` (e.g. :math:`Q(s_i, a_i)`, shape (N,)) and the
``target`` (the TD targets :math:`y_i`, treated as constants), and optionally
per-sample ``weights`` (importance-sampling weights of prioritized replay,
Schaul et al. 2016). They compute in the dtype of ``pred`` (float32 stays float32).
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOSSES", "huber_loss", "large_margin_loss", "mse_loss"]


def _check(pred, target, weights):
    pred = np.asarray(pred)
    target = np.asarray(target, dtype=pred.dtype)
    if pred.shape != target.shape:
        raise ValueError(f"pred and target must have the same shape, got {pred.shape} and {target.shape}")
    if weights is not None:
        weights = np.asarray(weights, dtype=pred.dtype)
        if weights.shape != pred.shape:
            raise ValueError(f"weights must have the shape of pred {pred.shape}, got {weights.shape}")
    return pred, target, weights


def mse_loss(pred, target, weights=None):
    r"""Mean squared error and its gradient (seed S0, Algorithm 1 line 14).

    .. math::
        L = \frac{1}{N}\sum_i w_i (q_i - y_i)^2, \qquad
        \frac{\partial L}{\partial q_i} = \frac{2}{N} w_i (q_i - y_i)

    Parameters
    ----------
    pred, target : ndarray, shape (N,) (any shape works; the mean is over all entries)
    weights : ndarray of the same shape, optional (all ones if None)

    Returns
    -------
    loss : scalar of ``pred.dtype``
    grad : ndarray like ``pred``, :math:`\partial L/\partial q`
    """
    pred, target, weights = _check(pred, target, weights)
    diff = pred - target
    flat = diff.reshape(-1)
    if weights is None:
        return np.dot(flat, flat) / diff.size, diff * (2.0 / diff.size)
    weighted = weights * diff
    return np.dot(weighted.reshape(-1), flat) / diff.size, weighted * (2.0 / diff.size)


def huber_loss(pred, target, delta=1.0, weights=None):
    r"""Huber loss (Huber 1964) and its gradient; with ``delta=1`` it is ``torch.nn.SmoothL1Loss()``.

    Quadratic for small errors, linear for large ones, so one wild target
    cannot produce a huge gradient (the error clipping of Mnih et al. 2015; the
    SmoothL1 of seed S1 eq. 44). With :math:`d_i = q_i - y_i`:

    .. math::
        \ell_\delta(d) = \begin{cases} \tfrac12 d^2 & |d| \le \delta \\
                                      \delta\,(|d| - \tfrac12\delta) & |d| > \delta \end{cases},
        \qquad L = \frac1N \sum_i w_i\,\ell_\delta(d_i), \qquad
        \frac{\partial L}{\partial q_i} = \frac{w_i}{N}\,\operatorname{clip}(d_i, -\delta, \delta)

    (``SmoothL1Loss(beta)`` equals :math:`\ell_\beta / \beta`; the two agree at 1.)

    Parameters
    ----------
    pred, target : ndarray, shape (N,)
    delta : float, default 1.0
    weights : ndarray of the same shape, optional

    Returns
    -------
    loss : scalar of ``pred.dtype``
    grad : ndarray like ``pred``
    """
    if not delta > 0:
        raise ValueError(f"delta must be positive, got {delta}")
    pred, target, weights = _check(pred, target, weights)
    diff = pred - target
    abs_diff = np.abs(diff)
    clipped = np.minimum(abs_diff, delta)  # min(|d|, delta)
    # l(d) = clipped * (|d| - clipped / 2): d^2 / 2 inside, delta (|d| - delta / 2) outside
    grad = np.copysign(clipped, diff)  # = clip(d, -delta, delta)
    grad *= 1.0 / diff.size
    linear_part = (abs_diff - 0.5 * clipped).reshape(-1)
    if weights is None:
        return np.dot(clipped.reshape(-1), linear_part) / diff.size, grad
    grad *= weights
    return np.dot((weights * clipped).reshape(-1), linear_part) / diff.size, grad


def large_margin_loss(q, expert_actions, margin=0.8):
    r"""The large-margin classification loss of DQfD (Hester et al. 2018, eq. 2) and its gradient.

    On a demonstrated state :math:`s` with the demonstrator's action :math:`a_E`:

    .. math::
        J_E(s) = \max_a \bigl[Q(s, a) + \ell(a_E, a)\bigr] - Q(s, a_E), \qquad
        \ell(a_E, a) = \begin{cases} 0 & a = a_E \\ m & a \ne a_E \end{cases}

    It is zero once :math:`Q(s, a_E)` beats every other action by at least the margin
    :math:`m`, so the greedy policy copies the demonstrator there and the TD loss sets
    the values. :math:`L = \frac1N \sum_i J_E(s_i)`; the (sub)gradient is
    :math:`+\frac1N` at the maximising action :math:`a^*_i` and :math:`-\frac1N` at
    :math:`a_{E,i}` (they cancel when :math:`a^*_i = a_{E,i}`). Ties of the max go to the
    lowest action index.

    Parameters
    ----------
    q : ndarray, shape (N, n_actions)
        :math:`Q(s_i, \cdot)`.
    expert_actions : ndarray of int, shape (N,)
    margin : float, default 0.8 (Hester et al.'s value)

    Returns
    -------
    loss : scalar of ``q.dtype``
    grad : ndarray like ``q``, :math:`\partial L / \partial Q`
    """
    q = np.asarray(q)
    expert = np.asarray(expert_actions)
    if q.ndim != 2 or expert.shape != (q.shape[0],):
        raise ValueError(f"large_margin_loss: q must be (N, n_actions) and expert_actions (N,), got "
                         f"{q.shape} and {expert.shape}")
    if not margin >= 0:
        raise ValueError(f"large_margin_loss: margin must be >= 0, got {margin}")
    n = q.shape[0]
    rows = np.arange(n)
    augmented = q + np.asarray(margin, dtype=q.dtype)
    augmented[rows, expert] = q[rows, expert]
    best = np.argmax(augmented, axis=1)
    loss = (augmented[rows, best] - q[rows, expert]).sum() / max(n, 1)
    grad = np.zeros_like(q)
    np.add.at(grad, (rows, best), 1.0 / n)
    np.add.at(grad, (rows, expert), -1.0 / n)
    return q.dtype.type(loss), grad


LOSSES = {"huber": huber_loss, "mse": mse_loss}
