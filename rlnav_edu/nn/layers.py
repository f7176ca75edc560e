r"""Layers with explicit forward and backward passes.

Every layer keeps what its backward pass needs from the last :meth:`forward`
call (its input, or its output) and writes its parameter gradients *over* the
previous ones (it never accumulates). The maths of each layer is a pure
function (``linear_forward`` / ``linear_backward``, ...) placed next to the
class that caches for it, so a lesson can call the rule on a 2 x 3 example.

Shapes: a minibatch is the first axis ``N``. ``Linear`` maps ``(N, in)`` to
``(N, out)``; ``Conv1d`` maps ``(N, C_in, L)`` to ``(N, C_out, L_out)``
(PyTorch's layout, so weights can be compared with ``torch.nn.Conv1d``).

Initialisation (from a seeded :class:`numpy.random.Generator`):

* ``"he"`` (Kaiming normal, He et al. 2015): :math:`W \sim \mathcal N(0, 2/n_{in})`, b = 0;
  the usual choice in front of a ReLU.
* ``"glorot"`` (Xavier uniform, Glorot & Bengio 2010):
  :math:`W \sim U(\pm\sqrt{6/(n_{in}+n_{out})})`, b = 0.
* ``"torch"`` (PyTorch's default for ``nn.Linear``/``nn.Conv1d``):
  :math:`W, b \sim U(\pm 1/\sqrt{n_{in}})`.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import as_strided

__all__ = [
    "INITS",
    "Conv1d",
    "Dropout",
    "DuelingHead",
    "Flatten",
    "Layer",
    "Linear",
    "ReLU",
    "dueling_backward",
    "dueling_forward",
    "init_weights",
    "linear_backward",
    "linear_forward",
    "relu_backward",
    "relu_forward",
]

INITS = ("he", "glorot", "torch")


def init_weights(shape, fan_in, fan_out, init, rng, dtype):
    """Draw a weight array and a bias scale for one layer.

    Parameters
    ----------
    shape : tuple of int
        Shape of the weight array.
    fan_in, fan_out : int
        Inputs and outputs feeding one unit (``in_channels * kernel_size`` for a convolution).
    init : {"he", "glorot", "torch"}
        The scheme (see the module docstring).
    rng : numpy.random.Generator
        Source of every random number.
    dtype : numpy dtype

    Returns
    -------
    W : ndarray of ``shape``
    bias_bound : float
        Half-width of the uniform bias initialisation (0 means zeros).
    """
    if init == "he":
        W = rng.normal(0.0, np.sqrt(2.0 / fan_in), size=shape)
        bias_bound = 0.0
    elif init == "glorot":
        bound = np.sqrt(6.0 / (fan_in + fan_out))
        W = rng.uniform(-bound, bound, size=shape)
        bias_bound = 0.0
    elif init == "torch":
        bound = 1.0 / np.sqrt(fan_in)
        W = rng.uniform(-bound, bound, size=shape)
        bias_bound = bound
    else:
        raise ValueError(f"init must be one of {INITS}, got {init!r}")
    return W.astype(dtype), bias_bound


class Layer:
    """Base class: a layer has parameters (maybe none) and forward/backward passes.

    ``params`` and ``grads`` are lists of arrays in the same order; a network
    may re-point them to views of one flat vector (see :mod:`rlnav_edu.nn.network`),
    so a layer always reads ``self.W`` and writes ``self.grad_W[...]`` in place.
    """

    param_names: tuple[str, ...] = ()

    @property
    def params(self) -> list[np.ndarray]:
        return [getattr(self, name) for name in self.param_names]

    @property
    def grads(self) -> list[np.ndarray]:
        return [getattr(self, "grad_" + name) for name in self.param_names]

    def forward(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Forward pass that keeps nothing for a backward pass (inference)."""
        return self.forward(x)

    def backward(self, grad_out: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        shapes = ", ".join(f"{n}{tuple(getattr(self, n).shape)}" for n in self.param_names)
        return f"{type(self).__name__}({shapes})"


# --------------------------------------------------------------------------- Linear


def linear_forward(x, W, b):
    """Affine map :math:`y = x W + b`.

    Parameters
    ----------
    x : ndarray, shape (N, in)
    W : ndarray, shape (in, out)
    b : ndarray, shape (out,)

    Returns
    -------
    y : ndarray, shape (N, out)
    """
    y = np.dot(x, W)
    y += b
    return y


def linear_backward(x, W, grad_out):
    r"""Backward pass of :math:`y = x W + b` (the chain rule, one line each).

    .. math::
        \frac{\partial L}{\partial x} = \frac{\partial L}{\partial y} W^\top, \qquad
        \frac{\partial L}{\partial W} = x^\top \frac{\partial L}{\partial y}, \qquad
        \frac{\partial L}{\partial b} = \sum_{n} \frac{\partial L}{\partial y_n}

    Parameters
    ----------
    x : ndarray, shape (N, in)
        The input of the forward pass.
    W : ndarray, shape (in, out)
    grad_out : ndarray, shape (N, out)
        :math:`\partial L / \partial y`.

    Returns
    -------
    grad_x : ndarray, shape (N, in)
    grad_W : ndarray, shape (in, out)
    grad_b : ndarray, shape (out,)
    """
    grad_x = np.dot(grad_out, W.T)
    grad_W = np.dot(x.T, grad_out)
    grad_b = grad_out.sum(axis=0)
    return grad_x, grad_W, grad_b


class Linear(Layer):
    """Fully connected layer :math:`y = x W + b` with ``W`` of shape (in, out).

    Parameters
    ----------
    in_features, out_features : int
    rng : numpy.random.Generator or int or None
        Generator (or seed) for the initial weights.
    init : {"he", "glorot", "torch"}
    dtype : numpy dtype, default float32
    """

    param_names = ("W", "b")

    def __init__(self, in_features, out_features, *, rng=None, init="he", dtype=np.float32):
        rng = np.random.default_rng(rng)
        self.in_features, self.out_features = int(in_features), int(out_features)
        self.W, bias_bound = init_weights(
            (self.in_features, self.out_features), self.in_features, self.out_features, init, rng, dtype
        )
        if bias_bound:
            self.b = rng.uniform(-bias_bound, bias_bound, size=self.out_features).astype(dtype)
        else:
            self.b = np.zeros(self.out_features, dtype=dtype)
        self.grad_W = np.zeros_like(self.W)
        self.grad_b = np.zeros_like(self.b)
        self._x = None
        self._ones = np.ones(0, dtype=dtype)  # sums over the batch as one BLAS call

    def forward(self, x):
        self._x = x
        return linear_forward(x, self.W, self.b)

    def predict(self, x):
        return linear_forward(x, self.W, self.b)

    def backward(self, grad_out, input_grad=True):
        r"""Write ``grad_W``, ``grad_b``; return :math:`\partial L/\partial x` (or None)."""
        x = self._x
        np.dot(x.T, grad_out, out=self.grad_W)  # x^T G
        if self._ones.shape[0] != grad_out.shape[0] or self._ones.dtype != grad_out.dtype:
            self._ones = np.ones(grad_out.shape[0], dtype=grad_out.dtype)
        np.dot(self._ones, grad_out, out=self.grad_b)  # sum_n G_n (faster than np.sum here)
        return np.dot(grad_out, self.W.T) if input_grad else None  # G W^T


# --------------------------------------------------------------------------- ReLU


def relu_forward(x):
    r""":math:`y = \max(x, 0)` elementwise."""
    return np.maximum(x, 0)


def relu_backward(y, grad_out):
    r""":math:`\partial L/\partial x = \partial L/\partial y \cdot [y > 0]` (0 at the kink, as torch)."""
    return grad_out * (y > 0)


class ReLU(Layer):
    """Rectified linear unit; caches its output for the backward pass."""

    def __init__(self):
        self._y = None

    def forward(self, x):
        self._y = relu_forward(x)
        return self._y

    def predict(self, x):
        return relu_forward(x)

    def backward(self, grad_out, input_grad=True):
        return relu_backward(self._y, grad_out)


# --------------------------------------------------------------------------- Flatten


class Flatten(Layer):
    """Reshape ``(N, d1, d2, ...)`` to ``(N, d1 * d2 * ...)``; backward reshapes back."""

    def __init__(self):
        self._shape = None

    def forward(self, x):
        self._shape = x.shape
        return x.reshape(x.shape[0], -1)

    def predict(self, x):
        return x.reshape(x.shape[0], -1)

    def backward(self, grad_out, input_grad=True):
        return grad_out.reshape(self._shape)


# --------------------------------------------------------------------------- Dropout


class Dropout(Layer):
    r"""Inverted dropout (Srivastava et al. 2014): zero each input with probability ``p`` in training.

    .. math:: y = x \odot m / (1 - p), \qquad m_i \sim \mathrm{Bernoulli}(1 - p)

    :meth:`forward` (training) draws a fresh mask from ``rng``; :meth:`predict`
    (inference) is the identity, which the :math:`1/(1 - p)` scaling makes the
    expected training output. Backward multiplies by the same scaled mask.

    Parameters
    ----------
    p : float in [0, 1)
        Drop probability (``p = 0`` is the identity in training too, and draws nothing).
    rng : numpy.random.Generator or int or None
        Source of every mask.
    """

    def __init__(self, p, *, rng=None):
        if isinstance(p, bool) or not 0.0 <= float(p) < 1.0:
            raise ValueError(f"Dropout: p must be a probability in [0, 1), got {p!r}")
        self.p = float(p)
        self.rng = np.random.default_rng(rng)
        self._mask = None

    def forward(self, x):
        x = np.asarray(x)
        if self.p == 0.0:
            self._mask = None
            return x
        keep = self.rng.random(x.shape) >= self.p
        self._mask = keep.astype(x.dtype) * x.dtype.type(1.0 / (1.0 - self.p))
        return x * self._mask

    def predict(self, x):
        return np.asarray(x)

    def backward(self, grad_out, input_grad=True):
        return grad_out if self._mask is None else grad_out * self._mask

    def __repr__(self) -> str:
        return f"Dropout(p={self.p})"


# --------------------------------------------------------------------------- Conv1d


def _pad_lc(x, padding, mode):
    """Pad a channels-last signal (N, L, C) along L; always returns a new C-contiguous array."""
    n, length, channels = x.shape
    if padding == 0:
        return np.ascontiguousarray(x)
    padded = np.empty((n, length + 2 * padding, channels), dtype=x.dtype)
    padded[:, padding : padding + length] = x
    if mode == "circular":
        padded[:, :padding] = x[:, length - padding :]
        padded[:, padding + length :] = x[:, :padding]
    else:
        padded[:, :padding] = 0
        padded[:, padding + length :] = 0
    return padded


def _unpad_lc(grad_padded, padding, mode):
    """Adjoint of :func:`_pad_lc`: cut the padding off, folding wrapped entries back."""
    if padding == 0:
        return grad_padded
    grad = grad_padded[:, padding:-padding]
    if mode == "circular":
        grad[:, -padding:] += grad_padded[:, :padding]
        grad[:, :padding] += grad_padded[:, -padding:]
    return grad


class Conv1d(Layer):
    r"""One-dimensional convolution (cross-correlation, as in every DL library).

    .. math::
        y_{n, o, l} = b_o + \sum_{c} \sum_{k=0}^{K-1} W_{o, c, k}\, \tilde x_{n, c, sl + k}

    where :math:`\tilde x` is the input padded by ``padding`` values on each
    side (zeros, or the other end of the scan with ``padding_mode="circular"``,
    which suits a 360° LiDAR whose first and last beams are neighbours) and
    :math:`s` is the stride. Output length :math:`L_{out} = \lfloor (L + 2p - K)/s \rfloor + 1`.

    Computed as one matrix product on the unfolded input ("im2col"): columns of
    shape ``(N * L_out, K * C_in)`` times the weights as a ``(K * C_in, C_out)``
    matrix. The backward pass is the same product transposed, and "col2im" adds
    each column's gradient back to the K input positions it was read from.

    The work is done in the *channels-last* layout ``(N, L, C)``
    (:meth:`forward_lc`, :meth:`predict_lc`, :meth:`backward_lc`, which
    :class:`~rlnav_edu.nn.network.TwoStreamNet` chains directly): there a window
    of K positions is one contiguous run of ``K * C_in`` numbers, so the columns
    are a strided *view* of the padded input copied once in long runs, and the
    product's ``(N * L_out, C_out)`` result already is the next layer's input.
    (The channels-first im2col gathers runs of only K numbers and transposes the
    output back: S1's LiDAR stream spent more time in those copies than in its
    matrix products.) :meth:`forward` / :meth:`backward` keep PyTorch's
    ``(N, C, L)`` layout and transpose around the channels-last core.

    Parameters
    ----------
    in_channels, out_channels, kernel_size : int
    stride : int, default 1
    padding : int, default 0
    padding_mode : {"zeros", "circular"}
    rng, init, dtype
        As for :class:`Linear` (fan-in is ``in_channels * kernel_size``).

    Shapes: ``W`` (C_out, C_in, K), ``b`` (C_out,), input (N, C_in, L), output (N, C_out, L_out).
    Used for S1's LiDAR stream (32, 64, 128 filters of kernels 16, 9, 4).
    """

    param_names = ("W", "b")

    def __init__(
        self,
        in_channels,
        out_channels,
        kernel_size,
        *,
        stride=1,
        padding=0,
        padding_mode="zeros",
        rng=None,
        init="he",
        dtype=np.float32,
    ):
        if padding_mode not in ("zeros", "circular"):
            raise ValueError(f"padding_mode must be 'zeros' or 'circular', got {padding_mode!r}")
        if min(in_channels, out_channels, kernel_size, stride) < 1 or padding < 0:
            raise ValueError(
                "Conv1d needs positive channels, kernel_size and stride and padding >= 0, got "
                f"({in_channels}, {out_channels}, {kernel_size}, stride={stride}, padding={padding})"
            )
        rng = np.random.default_rng(rng)
        self.in_channels, self.out_channels = int(in_channels), int(out_channels)
        self.kernel_size, self.stride, self.padding = int(kernel_size), int(stride), int(padding)
        self.padding_mode = padding_mode
        fan_in = self.in_channels * self.kernel_size
        self.W, bias_bound = init_weights(
            (self.out_channels, self.in_channels, self.kernel_size),
            fan_in,
            self.out_channels * self.kernel_size,
            init,
            rng,
            dtype,
        )
        if bias_bound:
            self.b = rng.uniform(-bias_bound, bias_bound, size=self.out_channels).astype(dtype)
        else:
            self.b = np.zeros(self.out_channels, dtype=dtype)
        self.grad_W = np.zeros_like(self.W)
        self.grad_b = np.zeros_like(self.b)
        self._cache = None
        self._ones = np.ones(0, dtype=dtype)

    def output_length(self, length: int) -> int:
        r""":math:`L_{out} = \lfloor (L + 2p - K)/s \rfloor + 1`."""
        return (length + 2 * self.padding - self.kernel_size) // self.stride + 1

    def weight_matrix(self) -> np.ndarray:
        """The weights as a ``(K * C_in, C_out)`` matrix: row ``k * C_in + c`` holds ``W[:, c, k]``."""
        k, c_in, c_out = self.kernel_size, self.in_channels, self.out_channels
        return self.W.transpose(2, 1, 0).reshape(k * c_in, c_out)

    def _columns_lc(self, x):
        """im2col in the channels-last layout: ``(N, L, C_in)`` -> ``(N * L_out, K * C_in)``."""
        if x.ndim != 3 or x.shape[2] != self.in_channels:
            raise ValueError(f"Conv1d expects channels-last input (N, L, {self.in_channels}), got {x.shape}")
        if self.padding_mode == "circular" and self.padding > x.shape[1]:
            raise ValueError(f"circular padding {self.padding} is longer than the signal ({x.shape[1]})")
        x_padded = _pad_lc(x, self.padding, self.padding_mode)
        n, padded_length, channels = x_padded.shape
        if padded_length < self.kernel_size:
            raise ValueError(f"Conv1d input of length {x.shape[1]} is shorter than the kernel")
        l_out = (padded_length - self.kernel_size) // self.stride + 1
        step_n, step_l, step_c = x_padded.strides
        windows = as_strided(
            x_padded,
            shape=(n, l_out, self.kernel_size * channels),
            strides=(step_n, self.stride * step_l, step_c),
            writeable=False,
        )
        columns = np.empty((n * l_out, self.kernel_size * channels), dtype=x_padded.dtype)
        columns.reshape(windows.shape)[...] = windows  # the one copy, in runs of K * C_in
        return columns, x_padded.shape, l_out

    def _apply_lc(self, columns, n, l_out):
        y = np.dot(columns, self.weight_matrix())
        y += self.b
        return y.reshape(n, l_out, self.out_channels)

    def forward_lc(self, x):
        """Forward pass on a channels-last signal: ``(N, L, C_in)`` -> C-contiguous ``(N, L_out, C_out)``."""
        columns, padded_shape, l_out = self._columns_lc(x)
        self._cache = (columns, padded_shape, l_out)
        return self._apply_lc(columns, x.shape[0], l_out)

    def predict_lc(self, x):
        """:meth:`forward_lc` without caching anything (inference)."""
        columns, _, l_out = self._columns_lc(x)
        return self._apply_lc(columns, x.shape[0], l_out)

    def backward_lc(self, grad_out, input_grad=True):
        r"""Backward pass of :meth:`forward_lc`; ``grad_out`` (N, L_out, C_out), returns (N, L, C_in) or None.

        With :math:`X` the columns, :math:`M` the weight matrix and :math:`G` the
        output gradient as an ``(N * L_out, C_out)`` matrix:
        :math:`\partial L/\partial M = X^\top G`, :math:`\partial L/\partial b = \sum_r G_r`,
        :math:`\partial L/\partial X = G M^\top`, then col2im (and un-padding).
        """
        columns, padded_shape, l_out = self._cache
        n = padded_shape[0]
        grad = np.ascontiguousarray(grad_out).reshape(n * l_out, self.out_channels)
        grad_matrix = np.dot(columns.T, grad)  # (K * C_in, C_out)
        grad_matrix = grad_matrix.reshape(self.kernel_size, self.in_channels, self.out_channels)
        self.grad_W[...] = grad_matrix.transpose(2, 1, 0)
        if self._ones.shape[0] != grad.shape[0] or self._ones.dtype != grad.dtype:
            self._ones = np.ones(grad.shape[0], dtype=grad.dtype)
        np.dot(self._ones, grad, out=self.grad_b)
        if not input_grad:
            return None
        grad_columns = np.dot(grad, self.weight_matrix().T)
        grad_columns = grad_columns.reshape(n, l_out, self.kernel_size, self.in_channels)
        grad_padded = np.zeros(padded_shape, dtype=grad_columns.dtype)
        stop = self.stride * (l_out - 1) + 1
        for k in range(self.kernel_size):
            grad_padded[:, k : k + stop : self.stride] += grad_columns[:, :, k]
        return _unpad_lc(grad_padded, self.padding, self.padding_mode)

    def _check_ncl(self, x):
        if x.ndim != 3 or x.shape[1] != self.in_channels:
            raise ValueError(f"Conv1d expects input (N, {self.in_channels}, L), got shape {x.shape}")
        return x.transpose(0, 2, 1)

    def forward(self, x):
        """``(N, C_in, L)`` -> ``(N, C_out, L_out)``, keeping what :meth:`backward` needs."""
        return np.ascontiguousarray(self.forward_lc(self._check_ncl(x)).transpose(0, 2, 1))

    def predict(self, x):
        return np.ascontiguousarray(self.predict_lc(self._check_ncl(x)).transpose(0, 2, 1))

    def backward(self, grad_out, input_grad=True):
        r"""Write ``grad_W``, ``grad_b``; return :math:`\partial L/\partial x`, (N, C_in, L) (or None)."""
        grad = self.backward_lc(grad_out.transpose(0, 2, 1), input_grad)
        return None if grad is None else np.ascontiguousarray(grad.transpose(0, 2, 1))

    def __repr__(self) -> str:
        return (
            f"Conv1d({self.in_channels}, {self.out_channels}, kernel_size={self.kernel_size}, "
            f"stride={self.stride}, padding={self.padding}, padding_mode={self.padding_mode!r})"
        )


# --------------------------------------------------------------------------- Dueling head


def dueling_forward(value, advantage):
    r"""Dueling aggregation (Wang et al. 2016, eq. 9).

    .. math:: Q(s, a) = V(s) + A(s, a) - \frac{1}{|\mathcal A|} \sum_{a'} A(s, a')

    Parameters
    ----------
    value : ndarray, shape (N, 1) (or (1,) for one state)
    advantage : ndarray, shape (N, n_actions) (or (n_actions,))

    Returns
    -------
    q : ndarray, shape (N, n_actions) (or (n_actions,))
    """
    return value + (advantage - advantage.mean(axis=-1, keepdims=True))


def dueling_backward(grad_q):
    r"""Gradients of :func:`dueling_forward` with respect to ``value`` and ``advantage``.

    .. math::
        \frac{\partial L}{\partial V} = \sum_a \frac{\partial L}{\partial Q_a}, \qquad
        \frac{\partial L}{\partial A_a} = \frac{\partial L}{\partial Q_a}
            - \frac{1}{|\mathcal A|} \sum_{a'} \frac{\partial L}{\partial Q_{a'}}
    """
    grad_value = grad_q.sum(axis=1, keepdims=True)
    grad_advantage = grad_q - grad_q.mean(axis=1, keepdims=True)
    return grad_value, grad_advantage


class DuelingHead(Layer):
    """Value and advantage streams on shared features, combined as in :func:`dueling_forward`.

    Two affine maps of the features ``h`` (N, in): :math:`V = h W_V + b_V` (N, 1)
    and :math:`A = h W_A + b_A` (N, n_actions). Used by D3QN (dueling double DQN, seed S3).

    Parameters
    ----------
    in_features, n_actions : int
    rng, init, dtype
        As for :class:`Linear`.
    """

    param_names = ("W_value", "b_value", "W_advantage", "b_advantage")

    def __init__(self, in_features, n_actions, *, rng=None, init="he", dtype=np.float32):
        rng = np.random.default_rng(rng)
        value = Linear(in_features, 1, rng=rng, init=init, dtype=dtype)
        advantage = Linear(in_features, n_actions, rng=rng, init=init, dtype=dtype)
        self.in_features, self.out_features = int(in_features), int(n_actions)
        self.W_value, self.b_value = value.W, value.b
        self.W_advantage, self.b_advantage = advantage.W, advantage.b
        for name in self.param_names:
            setattr(self, "grad_" + name, np.zeros_like(getattr(self, name)))
        self._x = None

    def predict(self, x):
        value = linear_forward(x, self.W_value, self.b_value)
        advantage = linear_forward(x, self.W_advantage, self.b_advantage)
        return dueling_forward(value, advantage)

    def forward(self, x):
        self._x = x
        return self.predict(x)

    def backward(self, grad_out, input_grad=True):
        grad_value, grad_advantage = dueling_backward(grad_out)
        x = self._x
        np.dot(x.T, grad_value, out=self.grad_W_value)
        np.sum(grad_value, axis=0, out=self.grad_b_value)
        np.dot(x.T, grad_advantage, out=self.grad_W_advantage)
        np.sum(grad_advantage, axis=0, out=self.grad_b_advantage)
        if not input_grad:
            return None
        return np.dot(grad_value, self.W_value.T) + np.dot(grad_advantage, self.W_advantage.T)
