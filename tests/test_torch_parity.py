"""The numpy networks, losses and optimisers against PyTorch, where torch is installed.

Same weights -> same outputs and gradients (float64, tight tolerances); Adam,
SGD and RMSprop steps = ``torch.optim``; Huber = ``SmoothL1Loss``; a whole
Double-DQN update = the same update written in torch. Skipped without torch
(``pip install -e '.[compare]'``).
"""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from rlnav_edu.agents.dqn import DQN  # noqa: E402
from rlnav_edu.nn import (  # noqa: E402
    MLP,
    SGD,
    Adam,
    Conv1d,
    DuelingHead,
    Linear,
    RMSProp,
    StepLR,
    TwoStreamNet,
    clip_grad_norm,
    huber_loss,
    mse_loss,
)

F64 = np.float64
nn = torch.nn


def _t(array, grad=False):
    return torch.tensor(np.asarray(array), requires_grad=grad)


def _copy_linear(ours: Linear, theirs):
    with torch.no_grad():
        theirs.weight.copy_(_t(ours.W.T))  # torch stores (out, in)
        theirs.bias.copy_(_t(ours.b))


def _torch_mlp(net: MLP):
    layers = []
    linears = net.layers[::2]
    for i, layer in enumerate(linears):
        torch_layer = nn.Linear(layer.in_features, layer.out_features, dtype=torch.float64)
        _copy_linear(layer, torch_layer)
        layers.append(torch_layer)
        if i < len(linears) - 1:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def _compare_grads(ours_grads, torch_params, rtol=1e-10):
    for mine, theirs in zip(ours_grads, torch_params):
        expected = theirs.grad.numpy()
        if mine.shape != expected.shape:  # Linear weights are transposed in torch
            expected = expected.T
        np.testing.assert_allclose(mine, expected, rtol=rtol, atol=1e-12)


def test_mlp_outputs_and_gradients_match_torch():
    net = MLP((5, 16, 8, 3), seed=0, dtype=F64, init="torch")
    reference = _torch_mlp(net)
    x = np.random.default_rng(1).standard_normal((7, 5))
    upstream = np.random.default_rng(2).standard_normal((7, 3))
    y = net.forward(x)
    grad_x = net.backward(upstream)
    x_t = _t(x, grad=True)
    y_t = reference(x_t)
    (y_t * _t(upstream)).sum().backward()
    np.testing.assert_allclose(y, y_t.detach().numpy(), rtol=1e-12)
    np.testing.assert_allclose(grad_x, x_t.grad.numpy(), rtol=1e-10)
    _compare_grads(net.grads, list(reference.parameters()))


@pytest.mark.parametrize(
    ("stride", "padding", "mode"), [(1, 1, "zeros"), (2, 3, "zeros"), (1, 2, "circular")]
)
def test_conv1d_matches_torch(stride, padding, mode):
    conv = Conv1d(3, 4, 5, stride=stride, padding=padding, padding_mode=mode, rng=0, dtype=F64, init="torch")
    reference = nn.Conv1d(3, 4, 5, stride=stride, padding=padding, padding_mode=mode, dtype=torch.float64)
    with torch.no_grad():
        reference.weight.copy_(_t(conv.W))
        reference.bias.copy_(_t(conv.b))
    x = np.random.default_rng(1).standard_normal((2, 3, 17))
    y = conv.forward(x)
    upstream = np.random.default_rng(2).standard_normal(y.shape)
    grad_x = conv.backward(upstream)
    x_t = _t(x, grad=True)
    y_t = reference(x_t)
    (y_t * _t(upstream)).sum().backward()
    np.testing.assert_allclose(y, y_t.detach().numpy(), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(grad_x, x_t.grad.numpy(), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(conv.grad_W, reference.weight.grad.numpy(), rtol=1e-10)
    np.testing.assert_allclose(conv.grad_b, reference.bias.grad.numpy(), rtol=1e-10)


def test_dueling_head_matches_torch():
    head = DuelingHead(6, 4, rng=0, dtype=F64, init="torch")
    x = np.random.default_rng(1).standard_normal((5, 6))
    upstream = np.random.default_rng(2).standard_normal((5, 4))
    q = head.forward(x)
    grad_x = head.backward(upstream)
    x_t = _t(x, grad=True)
    w_v, b_v, w_a, b_a = (_t(p, grad=True) for p in head.params)
    value, advantage = x_t @ w_v + b_v, x_t @ w_a + b_a
    q_t = value + advantage - advantage.mean(dim=1, keepdim=True)
    (q_t * _t(upstream)).sum().backward()
    np.testing.assert_allclose(q, q_t.detach().numpy(), rtol=1e-12)
    np.testing.assert_allclose(grad_x, x_t.grad.numpy(), rtol=1e-10)
    for mine, theirs in zip(head.grads, (w_v, b_v, w_a, b_a)):
        np.testing.assert_allclose(mine, theirs.grad.numpy(), rtol=1e-10)


def test_two_stream_net_matches_a_torch_build():
    net = TwoStreamNet(3, 30, 5, goal_hidden=(8, 6), channels=(4, 6), kernels=(7, 3), paddings=(1, 0),
                       head=(12,), seed=0, dtype=F64, init="torch")

    class Reference(nn.Module):
        def __init__(self):
            super().__init__()
            self.goal = nn.Sequential(nn.Linear(3, 8), nn.ReLU(), nn.Linear(8, 6), nn.ReLU())
            self.lidar = nn.Sequential(nn.Conv1d(1, 4, 7, padding=1), nn.ReLU(), nn.Conv1d(4, 6, 3),
                                       nn.ReLU(), nn.Flatten())
            self.head = nn.Sequential(nn.Linear(6 + net.n_lidar_features, 12), nn.ReLU(), nn.Linear(12, 5))

        def forward(self, x):
            features = torch.cat([self.goal(x[:, :3]), self.lidar(x[:, None, 3:])], dim=1)
            return self.head(features)

    reference = Reference().double()
    torch_params = list(reference.parameters())
    with torch.no_grad():
        for mine, theirs in zip(net.params, torch_params):
            theirs.copy_(_t(mine.T if mine.ndim == 2 else mine))
    x = np.random.default_rng(1).standard_normal((4, 33))
    upstream = np.random.default_rng(2).standard_normal((4, 5))
    q = net.forward(x)
    grad_x = net.backward(upstream)
    x_t = _t(x, grad=True)
    q_t = reference(x_t)
    (q_t * _t(upstream)).sum().backward()
    np.testing.assert_allclose(q, q_t.detach().numpy(), rtol=1e-10)
    np.testing.assert_allclose(grad_x, x_t.grad.numpy(), rtol=1e-9, atol=1e-12)
    _compare_grads(net.grads, torch_params, rtol=1e-9)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_huber_is_smooth_l1_and_mse_is_mse(dtype):
    rng = np.random.default_rng(0)
    pred, target = rng.normal(0, 2, 50).astype(dtype), rng.normal(0, 2, 50).astype(dtype)
    for ours, theirs in ((huber_loss, nn.SmoothL1Loss()), (mse_loss, nn.MSELoss())):
        loss, grad = ours(pred, target)
        pred_t = _t(pred, grad=True)
        loss_t = theirs(pred_t, _t(target))
        loss_t.backward()
        assert loss.dtype == dtype
        np.testing.assert_allclose(loss, loss_t.item(), rtol=1e-6)
        np.testing.assert_allclose(grad, pred_t.grad.numpy(), rtol=1e-6, atol=1e-9)


def _optimiser_parity(ours_cls, theirs_cls, ours_kwargs, theirs_kwargs, steps=5):
    rng = np.random.default_rng(0)
    params = [rng.standard_normal((4, 3)).astype(np.float32), rng.standard_normal(3).astype(np.float32)]
    torch_params = [_t(p.copy(), grad=True) for p in params]
    ours = ours_cls(params, **ours_kwargs)
    theirs = theirs_cls(torch_params, **theirs_kwargs)
    for _ in range(steps):
        grads = [rng.standard_normal(p.shape).astype(np.float32) for p in params]
        grads[0][0, 0] = 0.0  # a zero gradient entry (a dead unit)
        ours.step(grads)
        for p, g in zip(torch_params, grads):
            p.grad = _t(g.copy())
        theirs.step()
        for mine, tp in zip(params, torch_params):
            np.testing.assert_allclose(mine, tp.detach().numpy(), rtol=2e-6, atol=1e-7)


def test_adam_steps_match_torch():
    _optimiser_parity(Adam, torch.optim.Adam, {"lr": 1e-2}, {"lr": 1e-2})
    _optimiser_parity(Adam, torch.optim.Adam, {"lr": 3e-3, "betas": (0.8, 0.99), "eps": 1e-6},
                      {"lr": 3e-3, "betas": (0.8, 0.99), "eps": 1e-6}, steps=1)


def test_sgd_and_rmsprop_steps_match_torch():
    _optimiser_parity(SGD, torch.optim.SGD, {"lr": 0.1, "momentum": 0.9}, {"lr": 0.1, "momentum": 0.9})
    _optimiser_parity(RMSProp, torch.optim.RMSprop, {"lr": 1e-2}, {"lr": 1e-2})


def test_clipping_and_step_lr_match_torch():
    rng = np.random.default_rng(0)
    grads = [rng.normal(0, 5, (4, 3)), rng.normal(0, 5, 3)]
    torch_params = [_t(np.zeros_like(g), grad=True) for g in grads]
    for p, g in zip(torch_params, grads):
        p.grad = _t(g.copy())
    norm = clip_grad_norm(grads, 2.0)
    norm_t = torch.nn.utils.clip_grad_norm_(torch_params, 2.0)
    assert norm == pytest.approx(norm_t.item(), rel=1e-12)
    for g, p in zip(grads, torch_params):
        np.testing.assert_allclose(g, p.grad.numpy(), rtol=1e-12)
    ours = StepLR(SGD([np.zeros(1)], lr=0.5), step_size=3, gamma=0.5)
    theirs_opt = torch.optim.SGD([_t(np.zeros(1), grad=True)], lr=0.5)
    theirs = torch.optim.lr_scheduler.StepLR(theirs_opt, step_size=3, gamma=0.5)
    for _ in range(10):
        theirs_opt.step()
        theirs.step()
        assert ours.step() == pytest.approx(theirs_opt.param_groups[0]["lr"])


def test_a_whole_double_dqn_update_matches_torch():
    agent = DQN(4, 3, hidden=(16, 16), lr=1e-2, seed=0)
    agent.target.flat_params[...] += np.random.default_rng(9).normal(0, 0.1, agent.target.n_params)
    online, target = _torch_mlp(agent.online).float(), _torch_mlp(agent.target).float()
    optimizer = torch.optim.Adam(online.parameters(), lr=1e-2)
    rng = np.random.default_rng(1)
    for _ in range(3):
        batch = {
            "obs": rng.standard_normal((64, 4)).astype(np.float32),
            "actions": rng.integers(0, 3, 64),
            "rewards": rng.standard_normal(64).astype(np.float32),
            "next_obs": rng.standard_normal((64, 4)).astype(np.float32),
            "terminated": rng.random(64) < 0.2,
        }
        info = agent.update(batch)
        with torch.no_grad():
            next_obs = _t(batch["next_obs"])
            best = online(next_obs).argmax(dim=1, keepdim=True)
            td_target = _t(batch["rewards"]) + 0.99 * target(next_obs).gather(1, best).squeeze(1) * (
                1 - _t(batch["terminated"].astype(np.float32)))
        q_taken = online(_t(batch["obs"])).gather(1, _t(batch["actions"]).unsqueeze(1)).squeeze(1)
        loss = nn.functional.smooth_l1_loss(q_taken, td_target)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
        optimizer.step()
        assert info["loss"] == pytest.approx(loss.item(), rel=1e-5)
        for mine, theirs in zip(agent.online.params, online.parameters()):
            expected = theirs.detach().numpy()
            np.testing.assert_allclose(mine, expected.T if mine.ndim == 2 else expected, rtol=1e-4, atol=1e-6)
