"""The channels-last Conv1d / TwoStreamNet paths against the channels-first im2col code they replaced.

The reference functions below are the earlier implementation, kept verbatim in
maths (channels-first ``(N, C, L)`` im2col, col2im by strided adds), written as
pure functions on the layers' parameters. The fast paths must agree with them
to rounding: 1e-12 in float64, float32 rounding (1e-5 relative) in float32.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.lib.stride_tricks import sliding_window_view

from rlnav_edu.nn import Conv1d, DuelingHead, Linear, ReLU, TwoStreamNet, grad_check

F64 = np.float64


# ----------------------------------------------------------------------------- reference (old) code


def _pad(x, padding, mode):
    if padding == 0:
        return x
    if mode == "circular":
        return np.concatenate([x[:, :, -padding:], x, x[:, :, :padding]], axis=2)
    return np.pad(x, ((0, 0), (0, 0), (padding, padding)))


def _unpad(grad_padded, padding, mode):
    if padding == 0:
        return grad_padded
    grad = grad_padded[:, :, padding:-padding].copy()
    if mode == "circular":
        grad[:, :, -padding:] += grad_padded[:, :, :padding]
        grad[:, :, :padding] += grad_padded[:, :, -padding:]
    return grad


def old_conv_forward(conv, x):
    """Channels-first im2col: returns y (N, C_out, L_out) and the cache for :func:`old_conv_backward`."""
    c_out, c_in, k = conv.W.shape
    x_padded = _pad(x, conv.padding, conv.padding_mode)
    windows = sliding_window_view(x_padded, k, axis=2)[:, :, :: conv.stride, :]
    n, _, l_out, _ = windows.shape
    columns = windows.transpose(0, 2, 1, 3).reshape(n * l_out, c_in * k)
    y = np.dot(columns, conv.W.reshape(c_out, -1).T) + conv.b
    return y.reshape(n, l_out, c_out).transpose(0, 2, 1), (columns, x_padded.shape, l_out)


def old_conv_backward(conv, cache, grad_out):
    """Returns grad_x (N, C_in, L), grad_W, grad_b."""
    columns, padded_shape, l_out = cache
    c_out, c_in, k = conv.W.shape
    n = padded_shape[0]
    grad = grad_out.transpose(0, 2, 1).reshape(n * l_out, c_out)
    grad_W = np.dot(grad.T, columns).reshape(conv.W.shape)
    grad_b = grad.sum(axis=0)
    grad_columns = np.dot(grad, conv.W.reshape(c_out, -1)).reshape(n, l_out, c_in, k)
    grad_padded = np.zeros(padded_shape, dtype=grad_columns.dtype)
    stop = conv.stride * (l_out - 1) + 1
    for j in range(k):
        grad_padded[:, :, j : j + stop : conv.stride] += grad_columns[:, :, :, j].transpose(0, 2, 1)
    return _unpad(grad_padded, conv.padding, conv.padding_mode), grad_W, grad_b


def old_two_stream(net, x, grad_q, dtype=F64):
    """The old TwoStreamNet forward and backward in ``dtype``: q, grad_x and the flat gradient."""
    x = np.asarray(x, dtype=dtype)
    params = {id(layer): [np.asarray(p, dtype=dtype) for p in layer.params] for layer in net.layers}

    def as_dtype(layer):
        copy = object.__new__(type(layer))
        copy.__dict__.update(layer.__dict__)
        for name, value in zip(layer.param_names, params[id(layer)]):
            setattr(copy, name, value)
        return copy

    def dense_stack(layers, h):
        caches = []
        for layer in layers:
            if isinstance(layer, Linear):
                caches.append(("linear", as_dtype(layer), h))
                h = h @ params[id(layer)][0] + params[id(layer)][1]
            elif isinstance(layer, DuelingHead):
                w_v, b_v, w_a, b_a = params[id(layer)]
                caches.append(("dueling", as_dtype(layer), h))
                advantage = h @ w_a + b_a
                h = h @ w_v + b_v + advantage - advantage.mean(axis=1, keepdims=True)
            else:
                h = np.maximum(h, 0)
                caches.append(("relu", None, h))
        return h, caches

    def dense_back(caches, grad, grads):
        for kind, layer, cached in reversed(caches):
            if kind == "relu":
                grad = grad * (cached > 0)
            elif kind == "linear":
                grads[id(layer._original)] = [cached.T @ grad, grad.sum(axis=0)]
                grad = grad @ layer.W.T
            else:
                grad_v = grad.sum(axis=1, keepdims=True)
                grad_a = grad - grad.mean(axis=1, keepdims=True)
                grads[id(layer._original)] = [cached.T @ grad_v, grad_v.sum(axis=0), cached.T @ grad_a,
                                              grad_a.sum(axis=0)]
                grad = grad_v @ layer.W_value.T + grad_a @ layer.W_advantage.T
        return grad

    for layer in net.layers:
        layer._original = layer
    goal_features, goal_caches = dense_stack(net.goal_layers, x[:, : net.goal_dim])
    h, conv_caches = x[:, None, net.goal_dim :], []
    for layer in net.lidar_layers:
        if isinstance(layer, Conv1d):
            conv = as_dtype(layer)
            h, cache = old_conv_forward(conv, h)
            conv_caches.append((conv, cache))
        elif isinstance(layer, ReLU):
            h = np.maximum(h, 0)
            conv_caches.append((None, h))
    lidar_shape = h.shape
    features = np.concatenate([goal_features, h.reshape(h.shape[0], -1)], axis=1)
    q, head_caches = dense_stack(net.head_layers, features)

    grads = {}
    grad_features = dense_back(head_caches, np.asarray(grad_q, dtype=dtype), grads)
    grad_goal = dense_back(goal_caches, grad_features[:, : net.n_goal_features], grads)
    grad = grad_features[:, net.n_goal_features :].reshape(lidar_shape)
    for conv, cache in reversed(conv_caches):
        if conv is None:
            grad = grad * (cache > 0)
        else:
            grad, grad_W, grad_b = old_conv_backward(conv, cache, grad)
            grads[id(conv._original)] = [grad_W, grad_b]
    flat = np.concatenate([g.ravel() for layer in net.layers for g in grads.get(id(layer), [])])
    for layer in net.layers:
        del layer._original
    return q, np.concatenate([grad_goal, grad[:, 0, :]], axis=1), flat


def _close(actual, expected, dtype):
    scale = np.abs(expected).max()
    tolerance = 1e-12 if dtype == F64 else 1e-5
    assert np.abs(actual - expected).max() <= tolerance * scale, np.abs(actual - expected).max() / scale


# ----------------------------------------------------------------------------- Conv1d


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize(
    ("stride", "padding", "mode"),
    [(1, 0, "zeros"), (1, 1, "zeros"), (2, 3, "zeros"), (1, 2, "circular"), (3, 4, "circular"),
     (2, 0, "zeros")],
)
def test_conv1d_matches_the_channels_first_im2col(dtype, stride, padding, mode):
    rng = np.random.default_rng(0)
    conv = Conv1d(3, 5, 4, stride=stride, padding=padding, padding_mode=mode, rng=1, dtype=dtype,
                  init="torch")
    x = rng.standard_normal((4, 3, 13)).astype(dtype)
    expected, cache = old_conv_forward(conv, x)
    y = conv.forward(x)
    assert y.shape == expected.shape and y.dtype == dtype and y.flags.c_contiguous
    _close(y, expected, dtype)
    _close(conv.predict(x), expected, dtype)
    grad_out = rng.standard_normal(y.shape).astype(dtype)
    grad_x = conv.backward(grad_out)
    expected_x, expected_W, expected_b = old_conv_backward(conv, cache, grad_out)
    assert grad_x.shape == x.shape and grad_x.dtype == dtype
    _close(grad_x, expected_x, dtype)
    _close(conv.grad_W, expected_W, dtype)
    _close(conv.grad_b, expected_b, dtype)
    assert conv.backward(grad_out, input_grad=False) is None
    _close(conv.grad_W, expected_W, dtype)


def test_channels_last_methods_are_the_transposed_layer():
    rng = np.random.default_rng(3)
    conv = Conv1d(2, 4, 3, stride=2, padding=1, padding_mode="circular", rng=0, dtype=F64)
    x = rng.standard_normal((3, 2, 9))
    x_lc = x.transpose(0, 2, 1)  # a non-contiguous view is accepted as is
    y_lc = conv.forward_lc(x_lc)
    np.testing.assert_array_equal(y_lc.transpose(0, 2, 1), conv.forward(x))
    np.testing.assert_array_equal(conv.predict_lc(x_lc), y_lc)
    grad_out = rng.standard_normal(y_lc.shape)
    grad_lc = conv.backward_lc(grad_out)
    grad_W = conv.grad_W.copy()
    np.testing.assert_array_equal(conv.backward(grad_out.transpose(0, 2, 1)), grad_lc.transpose(0, 2, 1))
    np.testing.assert_array_equal(conv.grad_W, grad_W)
    np.testing.assert_array_equal(conv.weight_matrix()[2 * 2 + 1], conv.W[:, 1, 2])  # row k * C_in + c
    with pytest.raises(ValueError, match=r"channels-last input \(N, L, 2\)"):
        conv.forward_lc(x)


def test_strided_conv_gradients():
    conv = Conv1d(2, 3, 5, stride=2, padding=2, padding_mode="circular", rng=1, dtype=F64)
    errors = grad_check(conv, np.random.default_rng(0).standard_normal((2, 2, 12)), rng=2)
    assert max(errors.values()) < 1e-6, errors


# ----------------------------------------------------------------------------- TwoStreamNet

SMALL = {"goal_hidden": (5, 6), "channels": (3, 4), "kernels": (5, 3), "paddings": (2, 1), "head": (7,),
         "init": "torch"}


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize(
    "options",
    [SMALL, {**SMALL, "padding_mode": "circular", "strides": (2, 1)},
     {**SMALL, "dueling": True, "strides": (1, 3)}],
    ids=["zeros", "circular-strided", "dueling-strided"],
)
def test_two_stream_net_matches_the_old_code(dtype, options):
    net = TwoStreamNet(3, 24, 4, seed=0, dtype=dtype, **options)
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (6, 27)).astype(dtype)
    grad_q = rng.standard_normal((6, 4)).astype(dtype)
    q_expected, grad_x_expected, grads_expected = old_two_stream(net, x, grad_q)
    q = net.forward(x)
    assert q.dtype == dtype
    _close(q, q_expected, dtype)
    _close(net.predict(x), q_expected, dtype)
    _close(net.backward(grad_q), grad_x_expected, dtype)
    _close(net.flat_grads, grads_expected, dtype)
    net.forward(x)
    assert net.backward(grad_q, input_grad=False) is None
    _close(net.flat_grads, grads_expected, dtype)


def test_paper_size_net_matches_the_old_code_in_float32():
    """S1's 2,756,453-parameter network, float32 against the old maths in float64."""
    net = TwoStreamNet(seed=3)
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, (8, 107)).astype(np.float32)
    grad_q = rng.standard_normal((8, 5)).astype(np.float32)
    q_expected, grad_x_expected, grads_expected = old_two_stream(net, x, grad_q)
    _close(net.forward(x), q_expected, np.float32)
    _close(net.predict(x[0]), q_expected[0], np.float32)
    _close(net.backward(grad_q), grad_x_expected, np.float32)
    _close(net.flat_grads, grads_expected, np.float32)


def test_predict_between_forward_and_backward_changes_nothing():
    """DQN predicts the next states while the online net holds a forward pass for its backward."""
    net = TwoStreamNet(3, 24, 4, seed=0, dtype=F64, **SMALL)
    rng = np.random.default_rng(5)
    x, other = rng.standard_normal((4, 27)), rng.standard_normal((4, 27))
    grad_q = rng.standard_normal((4, 4))
    net.forward(x)
    expected = net.backward(grad_q).copy(), net.flat_grads.copy()
    net.forward(x)
    net.predict(other)
    net.predict(other[0])
    np.testing.assert_array_equal(net.backward(grad_q), expected[0])
    np.testing.assert_array_equal(net.flat_grads, expected[1])


def test_forward_leaves_its_input_alone():
    net = TwoStreamNet(3, 24, 4, seed=0, **SMALL)
    x = np.random.default_rng(0).uniform(-1, 1, (3, 27)).astype(np.float32)
    saved = x.copy()
    net.forward(x)
    net.backward(np.ones((3, 4), np.float32))
    net.predict(x)
    np.testing.assert_array_equal(x, saved)


def test_same_seed_same_initial_weights_as_before():
    """Values from the implementation before the speed work: saved agents keep loading."""
    net = TwoStreamNet(seed=0)
    flat = net.flat_params
    assert net.n_params == 2_756_453
    assert float(flat.astype(np.float64).sum()) == pytest.approx(13.629487336229703, rel=1e-12)
    assert float(np.abs(flat).astype(np.float64).sum()) == pytest.approx(37545.641745655696, rel=1e-12)
    assert flat[[0, 1000, 100_000, 2_000_000]].tolist() == pytest.approx(
        [0.10265829414129257, -0.047939278185367584, 0.013409402221441269, -0.016247430816292763], rel=1e-7)


def test_strides_shrink_the_head_and_match_torch():
    torch = pytest.importorskip("torch")
    net = TwoStreamNet(3, 40, 5, goal_hidden=(6,), channels=(4, 5), kernels=(6, 3), paddings=(1, 0),
                       strides=(2, 2), head=(9,), seed=1, dtype=F64, init="torch")
    assert net.n_lidar_features == 5 * ((((40 + 2 - 6) // 2 + 1) - 3) // 2 + 1)
    assert net.config["strides"] == [2, 2]
    nn = torch.nn
    goal = nn.Sequential(nn.Linear(3, 6), nn.ReLU())
    lidar = nn.Sequential(nn.Conv1d(1, 4, 6, stride=2, padding=1), nn.ReLU(), nn.Conv1d(4, 5, 3, stride=2),
                          nn.ReLU(), nn.Flatten())
    head = nn.Sequential(nn.Linear(6 + net.n_lidar_features, 9), nn.ReLU(), nn.Linear(9, 5))
    modules = nn.ModuleList([goal, lidar, head]).double()
    with torch.no_grad():
        for mine, theirs in zip(net.params, modules.parameters(), strict=True):
            theirs.copy_(torch.as_tensor(mine.T if mine.ndim == 2 else mine))
    x = np.random.default_rng(0).standard_normal((3, 43))
    x_t = torch.tensor(x, requires_grad=True)
    q_t = head(torch.cat([goal(x_t[:, :3]), lidar(x_t[:, None, 3:])], 1))
    upstream = np.random.default_rng(1).standard_normal((3, 5))
    (q_t * torch.as_tensor(upstream)).sum().backward()
    np.testing.assert_allclose(net.forward(x), q_t.detach().numpy(), rtol=1e-10)
    np.testing.assert_allclose(net.backward(upstream), x_t.grad.numpy(), rtol=1e-9, atol=1e-12)
    for mine, theirs in zip(net.grads, modules.parameters(), strict=True):
        expected = theirs.grad.numpy()
        np.testing.assert_allclose(mine, expected.T if mine.ndim == 2 else expected, rtol=1e-9, atol=1e-12)


def test_strides_must_match_the_other_conv_settings():
    with pytest.raises(ValueError, match="strides"):
        TwoStreamNet(channels=(4, 8), kernels=(5, 3), paddings=(0, 0), strides=(2,))
