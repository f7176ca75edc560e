"""Seed S3: LineTrack-v0 steps per second, and the image network's update beside torch.

Run ``python -m pytest tests/benchmarks/test_bench_s3.py --benchmark-enable -s``.

* ``line-track-step``: ``rlnav_edu/LineTrack-v0`` (48 x 64 camera frame rendered every step,
  resets included) replaying a seeded random action sequence through ``gymnasium.make``,
  beside CartPole-v1 in the same run (the loop of :mod:`tests.benchmarks.rollout`);
  steps/s = ``N_STEPS / mean``.
* ``s3-update``: one D3QN / DQN update (double or plain target, Huber loss, clipping, Adam)
  on a batch of 32 stacked uint8 frames, with the networks of the S3 experiment
  (:func:`rlnav_edu.papers.s3_line_tracking.make_agent`), against the same update written
  in torch (single thread both). With benchmarks enabled the numpy test also times both
  sides interleaved and prints the ratio (``interleaved_ratio`` of ``test_bench_dqn``).
  Skipped where torch is missing.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.papers.s3_line_tracking import make_agent
from tests.benchmarks.rollout import replay

N_STEPS = 5_000
BATCH = 32


def actions(n_actions: int) -> list[int]:
    return np.random.default_rng(0).integers(0, n_actions, N_STEPS).tolist()


@pytest.mark.benchmark(group="line-track-step")
def test_bench_gymnasium_cartpole_v1(benchmark):
    assert benchmark(replay, gym.make("CartPole-v1"), actions(2)) > 0


@pytest.mark.parametrize("track", ["oval", "s-curves"])
@pytest.mark.benchmark(group="line-track-step")
def test_bench_rlnav_edu_line_track_v0(benchmark, track):
    env = gym.make("rlnav_edu/LineTrack-v0", track=track)
    assert env.observation_space.shape == (48, 64)
    assert benchmark(replay, env, actions(4)) > 0


# ------------------------------------------------------------------ the image network's update


@pytest.fixture
def single_thread():
    torch = pytest.importorskip("torch")
    from threadpoolctl import threadpool_limits

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    limiter = threadpool_limits(limits=1)
    yield torch
    limiter.restore_original_limits()
    torch.set_num_threads(previous)


def _batch(agent, seed=0):
    rng = np.random.default_rng(seed)
    shape = (BATCH, *agent.obs_shape)
    return {"obs": rng.integers(0, 256, shape).astype(np.uint8), "actions": rng.integers(0, 4, BATCH),
            "rewards": rng.choice([1.0, 0.5, -1.0], BATCH).astype(np.float32),
            "next_obs": rng.integers(0, 256, shape).astype(np.uint8), "terminated": rng.random(BATCH) < 0.05}


class TorchImageDQN:
    """The same update in torch, CleanRL style (cleanrl/dqn_atari.py), with S3's two heads."""

    def __init__(self, torch, agent):
        nn = torch.nn
        config = agent.network_config
        self.torch, self.double, self.gamma = torch, agent.double, agent.gamma

        class Dueling(nn.Module):
            def __init__(self, body, value, advantage):
                super().__init__()
                self.body, self.value, self.advantage = body, value, advantage

            def forward(self, x):
                h = self.body(x)
                a = self.advantage(h)
                return self.value(h) + a - a.mean(dim=1, keepdim=True)

        def net():
            layers, c = [], config["in_shape"][0]
            for c_out, k, s in zip(config["channels"], config["kernels"], config["strides"]):
                layers += [nn.Conv2d(c, c_out, tuple(k), tuple(s)), nn.ReLU()]
                c = c_out
            if config["pool"] is not None:
                layers.append(nn.MaxPool2d(tuple(config["pool"])))
            body = nn.Sequential(*layers, nn.Flatten())
            n_features = agent.online.n_features
            hidden = config["hidden"]
            if config["dueling"]:
                value = nn.Sequential(nn.Linear(n_features, hidden), nn.ReLU(), nn.Linear(hidden, 1))
                advantage = nn.Sequential(nn.Linear(n_features, hidden), nn.ReLU(), nn.Linear(hidden, 4))
                return Dueling(body, value, advantage)
            return nn.Sequential(body, nn.Linear(n_features, hidden), nn.ReLU(), nn.Linear(hidden, 4))

        torch.manual_seed(0)
        self.q_network, self.target_network = net(), net()
        self.target_network.load_state_dict(self.q_network.state_dict())
        self.optimizer = torch.optim.Adam(self.q_network.parameters(), lr=agent.lr)

    def update(self, data):
        torch = self.torch
        obs, next_obs = data["obs"].float() / 255.0, data["next_obs"].float() / 255.0
        with torch.no_grad():
            target_q = self.target_network(next_obs)
            if self.double:
                best = self.q_network(next_obs).argmax(dim=1, keepdim=True)
                value = target_q.gather(1, best).squeeze(1)
            else:
                value = target_q.max(dim=1).values
            td_target = data["rewards"] + self.gamma * value * (1 - data["terminated"])
        old = self.q_network(obs).gather(1, data["actions"].unsqueeze(1)).squeeze(1)
        loss = torch.nn.functional.smooth_l1_loss(old, td_target)
        self.optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.q_network.parameters(), 10.0)
        self.optimizer.step()
        return loss.item()


def _torch_batch(torch, batch):
    return {"obs": torch.as_tensor(batch["obs"]), "actions": torch.as_tensor(batch["actions"]),
            "rewards": torch.as_tensor(batch["rewards"]), "next_obs": torch.as_tensor(batch["next_obs"]),
            "terminated": torch.as_tensor(batch["terminated"].astype(np.float32))}


SETTINGS = ["oval-d3qn", "oval-dqn"]


@pytest.mark.parametrize("setting", SETTINGS)
@pytest.mark.benchmark(group="s3-update")
def test_update_numpy(benchmark, single_thread, setting):
    from tests.benchmarks.test_bench_dqn import _report

    torch = single_thread
    agent = make_agent(setting, 0)
    agent.blas_threads = None
    batch = _batch(agent)
    assert np.isfinite(benchmark(agent.update, batch)["loss"])
    reference, torch_batch = TorchImageDQN(torch, agent), _torch_batch(torch, batch)
    _report(benchmark, f"s3 update {setting}", lambda: agent.update(batch),
            lambda: reference.update(torch_batch), calls=10, blocks=9)


@pytest.mark.parametrize("setting", SETTINGS)
@pytest.mark.benchmark(group="s3-update")
def test_update_torch(benchmark, single_thread, setting):
    torch = single_thread
    agent = make_agent(setting, 0)
    reference = TorchImageDQN(torch, agent)
    assert np.isfinite(benchmark(reference.update, _torch_batch(torch, _batch(agent))))
