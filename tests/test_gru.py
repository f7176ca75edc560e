"""nn's GRU, Dropout, LastStep and the history Q-networks: central differences, torch parity, DQN."""

from __future__ import annotations

import numpy as np
import pytest

from rlnav_edu.agents.dqn import DQN
from rlnav_edu.nn import (
    GRU,
    Dropout,
    GRUQNet,
    HistoryMLP,
    LastStep,
    Linear,
    Sequential,
    build_network,
    grad_check,
)

F64 = np.float64
TOL = 1e-6
N, T, D, H = 3, 4, 5, 4


def _assert_grads_ok(errors):
    worst = max(errors, key=errors.get)
    assert errors[worst] < TOL, f"{worst}: relative error {errors[worst]:.2e} (all: {errors})"


def _x(shape=(N, T, D), seed=0):
    return np.random.default_rng(seed).standard_normal(shape)


def _gru_reference(layer, x):
    """The equations of PyTorch's GRU documentation, one sample and one gate at a time (float64)."""
    h_size = layer.hidden_size
    W_ih, W_hh, b_ih, b_hh = (np.asarray(p, dtype=F64) for p in layer.params)
    blocks = [slice(k * h_size, (k + 1) * h_size) for k in range(3)]
    out = np.zeros((x.shape[0], x.shape[1], h_size))

    def sigmoid(a):
        return 1.0 / (1.0 + np.exp(-a))

    for i in range(x.shape[0]):
        h = np.zeros(h_size)
        for t in range(x.shape[1]):
            xt = x[i, t]
            r = sigmoid(xt @ W_ih[:, blocks[0]] + b_ih[blocks[0]] + h @ W_hh[:, blocks[0]] + b_hh[blocks[0]])
            z = sigmoid(xt @ W_ih[:, blocks[1]] + b_ih[blocks[1]] + h @ W_hh[:, blocks[1]] + b_hh[blocks[1]])
            g_n = h @ W_hh[:, blocks[2]] + b_hh[blocks[2]]
            n = np.tanh(xt @ W_ih[:, blocks[2]] + b_ih[blocks[2]] + r * g_n)
            h = (1.0 - z) * n + z * h
            out[i, t] = h
    return out


# ----------------------------------------------------------------------------- the layer


def test_gru_shapes_and_parameters():
    layer = GRU(D, H, rng=0)
    assert layer.param_names == ("W_ih", "W_hh", "b_ih", "b_hh")
    assert [p.shape for p in layer.params] == [(D, 3 * H), (H, 3 * H), (3 * H,), (3 * H,)]
    assert all(p.dtype == np.float32 for p in layer.params)
    bound = 1.0 / np.sqrt(H)
    assert all(np.abs(p).max() <= bound for p in layer.params)  # torch's U(-1/sqrt(H), 1/sqrt(H))
    y = layer.forward(_x().astype(np.float32))
    assert y.shape == (N, T, H) and y.dtype == np.float32
    assert layer.backward(np.ones_like(y)).shape == (N, T, D)
    assert layer.backward(np.ones_like(y), input_grad=False) is None


def test_gru_matches_the_equations_step_by_step():
    layer = GRU(D, H, rng=3, dtype=F64)
    x = _x()
    np.testing.assert_allclose(layer.forward(x), _gru_reference(layer, x), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(layer.predict(x), layer.forward(x))


def test_gru_glorot_init_and_same_seed_same_weights():
    a, b = GRU(D, H, rng=7, init="glorot"), GRU(D, H, rng=7, init="glorot")
    for p, q in zip(a.params, b.params):
        np.testing.assert_array_equal(p, q)
    assert not a.b_ih.any() and not a.b_hh.any()
    assert np.abs(a.W_hh).max() <= np.sqrt(6.0 / (2 * H))


@pytest.mark.parametrize("init", ["torch", "glorot"])
def test_gru_gradients(init):
    layer = GRU(D, H, rng=1, init=init, dtype=F64)
    if init == "glorot":  # nonzero biases, so their gradients are checked at a generic point
        for b in (layer.b_ih, layer.b_hh):
            b[...] = np.random.default_rng(5).uniform(-0.5, 0.5, b.shape)
    _assert_grads_ok(grad_check(layer, _x(), rng=2))


def test_gru_gradients_single_step_and_long_sequence():
    _assert_grads_ok(grad_check(GRU(D, H, rng=1, dtype=F64), _x((2, 1, D)), rng=2))
    _assert_grads_ok(grad_check(GRU(2, 3, rng=1, dtype=F64), _x((2, 12, 2)), rng=2))


def test_stacked_gru_gradients():
    rng = np.random.default_rng(4)
    net = Sequential([GRU(D, H, rng=rng, dtype=F64), GRU(H, 3, rng=rng, dtype=F64)], dtype=F64)
    _assert_grads_ok(grad_check(net, _x(), rng=2))


def test_gru_overwrites_gradients():
    layer = GRU(D, H, rng=0, dtype=F64)
    x, grad = _x(), _x((N, T, H), seed=1)
    layer.forward(x)
    first_input = layer.backward(grad)
    first = [g.copy() for g in layer.grads]
    second_input = layer.backward(grad)
    for g1, g2 in zip(first, layer.grads):
        np.testing.assert_array_equal(g1, g2)
    np.testing.assert_array_equal(first_input, second_input)


def test_gru_predict_keeps_the_forward_cache():
    layer = GRU(D, H, rng=0, dtype=F64)
    x, grad = _x(), _x((N, T, H), seed=1)
    layer.forward(x)
    expected = layer.backward(grad)
    layer.forward(x)
    layer.predict(_x(seed=9))  # inference between forward and backward changes nothing
    np.testing.assert_array_equal(layer.backward(grad), expected)


def test_gru_saturated_gates_stay_finite():
    layer = GRU(D, H, rng=0)
    y = layer.forward((1e4 * _x()).astype(np.float32))
    assert np.isfinite(y).all() and np.abs(y).max() <= 1.0
    assert np.isfinite(layer.backward(np.ones_like(y))).all()


def test_gru_bad_input():
    layer = GRU(D, H, rng=0)
    with pytest.raises(ValueError, match=r"GRU expects input \(N, T, 5\)"):
        layer.forward(np.zeros((N, D)))
    with pytest.raises(ValueError, match=r"got shape \(3, 4, 6\)"):
        layer.forward(np.zeros((N, T, D + 1)))
    with pytest.raises(ValueError, match="T >= 1"):
        layer.forward(np.zeros((N, 0, D)))
    with pytest.raises(ValueError, match="before forward"):
        GRU(D, H).backward(np.zeros((N, T, H)))
    layer.forward(np.zeros((N, T, D)))
    with pytest.raises(ValueError, match="grad_out of shape"):
        layer.backward(np.zeros((N, T + 1, H)))
    with pytest.raises(ValueError, match="init must be one of"):
        GRU(D, H, init="he")
    with pytest.raises(ValueError, match="hidden_size must be a positive integer"):
        GRU(D, 0)


# ----------------------------------------------------------------------------- LastStep, Dropout


def test_last_step():
    x = _x()
    layer = LastStep()
    np.testing.assert_array_equal(layer.forward(x), x[:, -1])
    grad = layer.backward(np.ones((N, D)))
    assert grad.shape == x.shape and grad[:, -1].all() and not grad[:, :-1].any()
    _assert_grads_ok(grad_check(LastStep(), x, rng=1))
    with pytest.raises(ValueError, match=r"LastStep expects a sequence \(N, T, H\)"):
        layer.forward(np.zeros((N, D)))


def test_dropout():
    x = np.ones((200, 50))
    layer = Dropout(0.25, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(layer.predict(x), x)  # inference: the identity
    y = layer.forward(x)
    kept = y != 0
    np.testing.assert_allclose(y[kept], 1.0 / 0.75)  # inverted dropout's scaling
    assert abs(kept.mean() - 0.75) < 0.02
    expected = (np.random.default_rng(0).random(x.shape) >= 0.25) / 0.75  # the mask from the generator
    np.testing.assert_array_equal(y, expected)
    grad = np.random.default_rng(1).standard_normal(x.shape)
    np.testing.assert_array_equal(layer.backward(grad), grad * expected)  # backward uses the mask
    np.testing.assert_array_equal(Dropout(0.0, rng=0).forward(x), x)
    with pytest.raises(ValueError, match=r"p must be a probability in \[0, 1\)"):
        Dropout(1.0, rng=0)


# ----------------------------------------------------------------------------- torch parity


def _torch_gru(layers, torch):
    """``torch.nn.GRU`` (batch_first, float64) holding the weights of a list of our layers."""
    ref = torch.nn.GRU(layers[0].input_size, layers[0].hidden_size, num_layers=len(layers),
                       batch_first=True).double()
    with torch.no_grad():
        for k, layer in enumerate(layers):
            for name, value in zip(("weight_ih", "weight_hh", "bias_ih", "bias_hh"), layer.params):
                getattr(ref, f"{name}_l{k}").copy_(torch.as_tensor(value.T if value.ndim == 2 else value))
    return ref


@pytest.mark.parametrize("num_layers", [1, 3])
def test_gru_matches_torch(num_layers):
    torch = pytest.importorskip("torch")
    rng = np.random.default_rng(11)
    layers = [GRU(D if k == 0 else H, H, rng=rng, dtype=F64) for k in range(num_layers)]
    ours = Sequential(layers, dtype=F64)
    ref = _torch_gru(layers, torch)
    x, grad = _x((N, 6, D), seed=3), _x((N, 6, H), seed=4)
    x_t = torch.tensor(x, requires_grad=True)
    y_t, h_n = ref(x_t)
    y_t.backward(torch.tensor(grad))
    y = ours.forward(x)
    np.testing.assert_allclose(y, y_t.detach().numpy(), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(y[:, -1], h_n[-1].detach().numpy(), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(ours.backward(grad), x_t.grad.numpy(), rtol=1e-10, atol=1e-12)
    for k, layer in enumerate(layers):
        for name, g in zip(("weight_ih", "weight_hh", "bias_ih", "bias_hh"), layer.grads):
            expected = getattr(ref, f"{name}_l{k}").grad.numpy()
            np.testing.assert_allclose(g.T if g.ndim == 2 else g, expected, rtol=1e-10, atol=1e-12,
                                       err_msg=f"{name}_l{k}")


def test_gru_float32_matches_torch():
    torch = pytest.importorskip("torch")
    layer = GRU(30, 64, rng=0)
    ref = _torch_gru([layer], torch).float()
    x = _x((64, 8, 30)).astype(np.float32)
    np.testing.assert_allclose(layer.predict(x), ref(torch.as_tensor(x))[0].detach().numpy(), atol=2e-6)


# ----------------------------------------------------------------------------- the networks

GRU_CONFIG = {"type": "gru", "obs_dim": D, "n_actions": 8, "hidden_size": H, "num_layers": 3, "fc": 6}
HISTORY_CONFIG = {"type": "history_mlp", "obs_dim": D, "history": T, "hidden": [7, 6], "n_actions": 8}


@pytest.mark.parametrize("config", [GRU_CONFIG, HISTORY_CONFIG], ids=["gru", "history_mlp"])
def test_history_network_gradients_and_rebuild(config):
    net = build_network({**config, "dtype": "float64"}, seed=0)
    assert isinstance(net, GRUQNet if config["type"] == "gru" else HistoryMLP)
    x = _x()
    x[np.abs(x) < 0.05] = 0.5
    _assert_grads_ok(grad_check(net, x, rng=1))
    assert net.forward(x).shape == (N, 8)
    np.testing.assert_allclose(net.predict(x[0]), net.predict(x)[0], rtol=1e-12)  # one window: (n_actions,)
    twin = build_network(net.config, seed=0)
    assert twin.config == net.config
    np.testing.assert_array_equal(twin.flat_params, net.flat_params)  # same seed, same weights
    clone = net.clone()
    np.testing.assert_array_equal(clone.predict(x), net.predict(x))


def test_gru_network_architecture_is_s0s():
    net = GRUQNet(24, 8, seed=0)  # 3 GRU layers of 64, FC 64, 8 Q-values (S0 §4.2)
    kinds = [type(layer).__name__ for layer in net.layers]
    assert kinds == ["GRU", "GRU", "GRU", "LastStep", "Linear", "ReLU", "Linear"]
    assert (net.layers[4].W.shape, net.layers[6].W.shape) == ((64, 64), (64, 8))
    gru_params = 3 * 64 * (24 + 64 + 2) + 2 * 3 * 64 * (64 + 64 + 2)
    assert net.n_params == gru_params + 64 * 64 + 64 + 64 * 8 + 8


def test_gru_network_dropout_train_only_and_seeded():
    config = {**GRU_CONFIG, "dropout": 0.5, "dtype": "float64"}
    a, b = build_network(config, seed=3), build_network(config, seed=3)
    without = build_network({**config, "dropout": 0.0}, seed=3)
    kinds = [type(layer).__name__ for layer in a.layers]
    assert kinds[:5] == ["GRU", "Dropout", "GRU", "Dropout", "GRU"]
    np.testing.assert_array_equal(a.flat_params, without.flat_params)  # p does not change the weights
    x = _x()
    np.testing.assert_array_equal(a.predict(x), without.predict(x))  # inference: no dropout
    np.testing.assert_array_equal(a.forward(x), b.forward(x))  # same seed, same masks
    assert not np.array_equal(a.forward(x), without.forward(x))


def test_history_networks_bad_input():
    gru, mlp = build_network(GRU_CONFIG, seed=0), build_network(HISTORY_CONFIG, seed=0)
    with pytest.raises(ValueError, match=r"GRUQNet expects observation windows \(N, T, 5\)"):
        gru.predict(np.zeros((N, T, D + 1)))
    with pytest.raises(ValueError, match="batch of windows"):
        gru.forward(np.zeros((T, D)))
    with pytest.raises(ValueError, match=r"HistoryMLP expects observation windows \(N, 4, 5\)"):
        mlp.predict(np.zeros((N, T + 1, D)))
    with pytest.raises(ValueError, match="positive integer"):
        GRUQNet(D, 8, num_layers=0)
    with pytest.raises(ValueError, match=r"network type 'gru' needs the keys \['obs_dim'\]"):
        build_network({"type": "gru", "n_actions": 8})


def _batch(rng, n, shape, n_actions):
    return {
        "obs": rng.standard_normal((n, *shape)).astype(np.float32),
        "actions": rng.integers(0, n_actions, n),
        "rewards": rng.standard_normal(n).astype(np.float32),
        "next_obs": rng.standard_normal((n, *shape)).astype(np.float32),
        "terminated": rng.random(n) < 0.1,
    }


@pytest.mark.parametrize(
    "network",
    [
        {"type": "gru", "obs_dim": D, "n_actions": 8, "hidden_size": 16, "num_layers": 3, "fc": 16,
         "dropout": 0.1},
        {"type": "history_mlp", "obs_dim": D, "history": 8, "hidden": [32, 32], "n_actions": 8},
    ],
    ids=["gru", "history_mlp"],
)
def test_dqn_trains_on_observation_windows(network):
    agent = DQN(obs_dim=(8, D), n_actions=8, network=network, seed=0, buffer_size=100, batch_size=16,
                lr=3e-3)
    rng = np.random.default_rng(0)
    window = rng.standard_normal((8, D)).astype(np.float32)
    assert agent.q_values(window).shape == (8,)
    assert 0 <= agent.greedy(window) < 8
    assert np.isfinite(agent.update(_batch(rng, 16, (8, D), 8))["loss"])
    batch = _batch(rng, 16, (8, D), 8)
    batch["terminated"][:] = True  # fixed targets: the loss must fall
    losses = [agent.update(batch)["loss"] for _ in range(50)]
    assert losses[-1] < 0.5 * losses[0], losses[::10]
    rebuilt = build_network(agent.online.config)
    assert rebuilt.config == agent.online.config


def test_sequential_of_grus_feeds_a_linear_head():
    rng = np.random.default_rng(0)
    net = Sequential([GRU(D, H, rng=rng, dtype=F64), LastStep(), Linear(H, 2, rng=rng, dtype=F64)], dtype=F64)
    _assert_grads_ok(grad_check(net, _x(), rng=1))
