r"""Gradient checking by central differences.

.. math::
    \frac{\partial f}{\partial \theta_j} \approx
    \frac{f(\theta + \varepsilon e_j) - f(\theta - \varepsilon e_j)}{2\varepsilon}

with error :math:`O(\varepsilon^2)`. Compare with backpropagation in float64:
a relative error near 1e-9 means the backward pass is right; 1e-2 means it is wrong.
"""

from __future__ import annotations

import numpy as np

__all__ = ["grad_check", "numerical_gradient", "relative_error"]


def numerical_gradient(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central-difference gradient of the scalar function ``f()`` with respect to the array ``x``.

    ``f`` takes no argument and reads ``x`` (which is perturbed in place, one entry
    at a time, and restored).

    Returns
    -------
    ndarray like ``x`` (float64)
    """
    grad = np.zeros(x.shape, dtype=np.float64)
    flat = x.reshape(-1)
    if not np.shares_memory(flat, x):
        raise ValueError("numerical_gradient needs a contiguous array it can perturb in place")
    out = grad.reshape(-1)
    for j in range(flat.size):
        saved = flat[j]
        flat[j] = saved + eps
        f_plus = float(f())
        flat[j] = saved - eps
        f_minus = float(f())
        flat[j] = saved
        out[j] = (f_plus - f_minus) / (2.0 * eps)
    return grad


def relative_error(analytic: np.ndarray, numeric: np.ndarray) -> float:
    r""":math:`\lVert a - n \rVert_2 / \max(\lVert a \rVert_2 + \lVert n \rVert_2, 10^{-12})`."""
    analytic = np.asarray(analytic, dtype=np.float64)
    numeric = np.asarray(numeric, dtype=np.float64)
    scale = max(float(np.linalg.norm(analytic) + np.linalg.norm(numeric)), 1e-12)
    return float(np.linalg.norm(analytic - numeric)) / scale


def grad_check(model, x: np.ndarray, *, rng=None, eps: float = 1e-6) -> dict[str, float]:
    r"""Check ``model.backward`` against central differences.

    Uses the scalar :math:`f = \sum_{ij} R_{ij}\, y_{ij}` with ``y = model.forward(x)``
    and a fixed random ``R`` (so every output gets a different weight), whose
    gradient with respect to ``y`` is ``R`` itself.

    Parameters
    ----------
    model : a layer or network with ``forward``, ``backward`` and ``params``/``grads``
        Use float64 parameters (``dtype=np.float64``) for a meaningful check.
    x : ndarray
        Input batch (float64; perturbed in place during the check, then restored).
    rng : numpy.random.Generator or int, optional
        For ``R``.
    eps : float, default 1e-6

    Returns
    -------
    dict
        Relative error (:func:`relative_error`) for ``"input"`` and each parameter
        (``"param_0"``, ``"param_1"``, ... in the order of ``model.params``).
    """
    rng = np.random.default_rng(rng)
    x = np.array(x, dtype=np.float64)
    y = model.forward(x)
    weights = rng.standard_normal(y.shape)

    def objective():
        return float(np.sum(model.forward(x) * weights))

    model.forward(x)
    grad_input = model.backward(weights)
    analytic = [np.array(g, dtype=np.float64) for g in model.grads]
    errors = {"input": relative_error(grad_input, numerical_gradient(objective, x, eps))}
    for i, (p, g) in enumerate(zip(model.params, analytic)):
        errors[f"param_{i}"] = relative_error(g, numerical_gradient(objective, p, eps))
    return errors
