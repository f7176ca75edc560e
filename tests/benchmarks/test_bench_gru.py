"""One GRU layer, forward + backward (full BPTT): numpy ``rlnav_edu.nn.GRU`` vs ``torch.nn.GRU``.

Run ``python -m pytest tests/benchmarks/test_bench_gru.py --benchmark-enable -s``.
A batch of 64 sequences of 8 steps (seed S0's window), 30 inputs, hidden size 64,
float32, one thread both (``torch.set_num_threads(1)``; numpy's BLAS limited by
threadpoolctl). Both sides compute all hidden states, then the input and weight
gradients of the same output gradient. With benchmarks enabled the numpy test
also times both sides interleaved and stores ``interleaved_ratio`` (torch time /
numpy time: > 1 means numpy is faster) in ``extra_info``. Skipped where torch is
not installed. Issue 12's target: numpy >= 2x faster.
"""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from rlnav_edu.nn import GRU  # noqa: E402
from tests.benchmarks.test_bench_dqn import _report  # noqa: E402
from tests.benchmarks.test_bench_two_stream import _single_thread  # noqa: E402, F401  (autouse: 1 thread)

BATCH, STEPS, INPUT, HIDDEN = 64, 8, 30, 64


def _data(seed=0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (BATCH, STEPS, INPUT)).astype(np.float32)
    grad = rng.standard_normal((BATCH, STEPS, HIDDEN)).astype(np.float32)
    return x, grad


class NumpyGRU:
    def __init__(self):
        self.layer = GRU(INPUT, HIDDEN, rng=0)
        self.x, self.grad = _data()

    def step(self):
        self.layer.forward(self.x)
        return self.layer.backward(self.grad)


class TorchGRU:
    """``torch.nn.GRU`` with the numpy layer's weights; forward, then backward of the same gradient."""

    def __init__(self, layer: GRU):
        self.gru = torch.nn.GRU(INPUT, HIDDEN, batch_first=True)
        with torch.no_grad():
            names = ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0")
            for name, value in zip(names, layer.params):
                getattr(self.gru, name).copy_(torch.as_tensor(value.T if value.ndim == 2 else value))
        x, grad = _data()
        self.x, self.grad = torch.tensor(x, requires_grad=True), torch.as_tensor(grad)

    def step(self):
        self.gru.zero_grad(set_to_none=True)
        self.x.grad = None
        out, _ = self.gru(self.x)
        out.backward(self.grad)
        return self.x.grad


def test_torch_twin_computes_the_same_gradients():
    """The comparison is fair only if both sides compute the same thing."""
    ours = NumpyGRU()
    theirs = TorchGRU(ours.layer)
    np.testing.assert_allclose(ours.step(), theirs.step().numpy(), rtol=1e-4, atol=1e-5)
    expected = theirs.gru.weight_hh_l0.grad.numpy()
    np.testing.assert_allclose(ours.layer.grad_W_hh.T, expected, rtol=1e-4, atol=1e-4)


@pytest.mark.benchmark(group="gru-forward-backward")
def test_gru_numpy(benchmark):
    ours = NumpyGRU()
    theirs = TorchGRU(ours.layer)
    assert np.isfinite(benchmark(ours.step)).all()
    _report(benchmark, f"GRU fwd+bwd {BATCH}x{STEPS}x{INPUT} -> {HIDDEN}", ours.step, theirs.step,
            calls=20, blocks=15)


@pytest.mark.benchmark(group="gru-forward-backward")
def test_gru_torch(benchmark):
    theirs = TorchGRU(NumpyGRU().layer)
    assert torch.isfinite(benchmark(theirs.step)).all()
