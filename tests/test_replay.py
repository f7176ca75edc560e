"""rlnav_edu.replay: ring overwrite, dtypes, n-step sums, collision quota, sum-tree sampling frequencies."""

from __future__ import annotations

import numpy as np
import pytest

from rlnav_edu.replay import CollisionReplay, PrioritizedReplay, ReplayBuffer, SumTree, n_step_return


def _fill(buffer, n, obs_dim=3, start=0, **extra):
    for i in range(start, start + n):
        obs = np.full(obs_dim, i, dtype=np.float32)
        buffer.add(obs, i % 2, float(i), obs + 1, i % 5 == 4, **extra)


def test_ring_overwrites_the_oldest_and_keeps_dtypes():
    buffer = ReplayBuffer(4, 3)
    _fill(buffer, 6)
    assert len(buffer) == 4 and buffer.pos == 2 and buffer.n_added == 6
    # slots 0, 1 hold transitions 4, 5; slots 2, 3 still hold 2, 3
    np.testing.assert_array_equal(buffer.rewards, [4.0, 5.0, 2.0, 3.0])
    np.testing.assert_array_equal(buffer.obs[:, 0], [4, 5, 2, 3])
    np.testing.assert_array_equal(buffer.next_obs[:, 0], [5, 6, 3, 4])
    np.testing.assert_array_equal(buffer.terminated, [True, False, False, False])
    batch = buffer.sample(10, np.random.default_rng(0))
    assert batch["obs"].shape == (10, 3) and batch["obs"].dtype == np.float32
    assert batch["next_obs"].shape == (10, 3) and batch["next_obs"].dtype == np.float32
    assert batch["actions"].dtype == np.int64 and batch["actions"].shape == (10,)
    assert batch["rewards"].dtype == np.float32 and batch["terminated"].dtype == bool
    assert "discount" not in batch
    # every sampled row is one consistent stored transition
    np.testing.assert_array_equal(batch["next_obs"][:, 0], batch["obs"][:, 0] + 1)
    np.testing.assert_array_equal(batch["rewards"], batch["obs"][:, 0])
    assert set(batch["rewards"]) <= {2.0, 3.0, 4.0, 5.0}


def test_sampling_is_uniform_and_seeded():
    buffer = ReplayBuffer(10, 1)
    _fill(buffer, 10, obs_dim=1)
    a = buffer.sample(50_000, np.random.default_rng(1))
    b = buffer.sample(50_000, np.random.default_rng(1))
    np.testing.assert_array_equal(a["indices"], b["indices"])
    counts = np.bincount(a["indices"], minlength=10)
    assert np.all(np.abs(counts - 5000) < 5 * np.sqrt(5000 * 0.9))
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(3, 1).sample(2, np.random.default_rng(0))


def test_image_like_observations_and_errors():
    buffer = ReplayBuffer(5, (2, 4), obs_dtype=np.uint8)
    buffer.add(np.ones((2, 4)), 1, 0.5, np.zeros((2, 4)), False)
    batch = buffer.sample(3, np.random.default_rng(0))
    assert batch["obs"].shape == (3, 2, 4) and batch["obs"].dtype == np.uint8
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, 3)


def test_n_step_returns_by_hand_and_truncation_bootstraps():
    gamma = 0.5
    assert n_step_return([1.0, 2.0, 4.0], gamma) == pytest.approx(1 + 1 + 1)
    buffer = ReplayBuffer(10, 1, n_step=2, gamma=gamma)
    obs = [np.array([float(i)]) for i in range(5)]
    buffer.add(obs[0], 0, 1.0, obs[1], False)
    assert len(buffer) == 0  # the window is not full yet
    buffer.add(obs[1], 0, 2.0, obs[2], False)
    buffer.add(obs[2], 0, 4.0, obs[3], False)
    buffer.add(obs[3], 0, 8.0, obs[4], True, truncated=True)  # a terminal step: window flushed
    assert len(buffer) == 4
    np.testing.assert_allclose(buffer.rewards[:4], [1 + 0.5 * 2, 2 + 0.5 * 4, 4 + 0.5 * 8, 8])
    np.testing.assert_array_equal(buffer.obs[:4, 0], [0, 1, 2, 3])
    np.testing.assert_array_equal(buffer.next_obs[:4, 0], [2, 3, 4, 4])
    np.testing.assert_allclose(buffer.discount[:4], [0.25, 0.25, 0.25, 0.5])
    np.testing.assert_array_equal(buffer.terminated[:4], [False, False, True, True])
    # a time limit flushes the window too, but every target still bootstraps
    buffer = ReplayBuffer(10, 1, n_step=3, gamma=gamma)
    buffer.add(obs[0], 0, 1.0, obs[1], False)
    buffer.add(obs[1], 0, 1.0, obs[2], False, truncated=True)
    assert len(buffer) == 2
    np.testing.assert_array_equal(buffer.terminated[:2], [False, False])
    np.testing.assert_allclose(buffer.discount[:2], [0.25, 0.5])
    np.testing.assert_array_equal(buffer.next_obs[:2, 0], [2, 2])
    assert "discount" in buffer.sample(2, np.random.default_rng(0))


def test_collision_replay_quota_per_minibatch():
    replay = CollisionReplay(100, 2, collision_reward=-10.0, collision_batch=8)
    assert replay.collisions.capacity == 50  # half the regular capacity (S1)
    rng = np.random.default_rng(0)
    for _ in range(60):
        replay.add(np.zeros(2), 0, -0.1, np.zeros(2), False)
    batch = replay.sample(32, rng)
    assert not batch["collision"].any()  # nothing collided yet: all from the regular ring
    replay.add(np.ones(2), 1, -10.0, np.ones(2), True)
    replay.add(np.ones(2) * 2, 2, 0.0, np.ones(2), True, collision=True)  # explicit flag
    assert len(replay.collisions) == 2 and len(replay.regular) == 60
    for _ in range(20):
        batch = replay.sample(32, rng)
        assert batch["collision"].sum() == 8
        collided = batch["collision"]
        assert np.all(batch["obs"][collided] >= 1) and np.all(batch["obs"][~collided] == 0)
        assert batch["obs"].shape == (32, 2)


def test_sum_tree_sums_and_find():
    tree = SumTree(5)
    tree.set([0, 1, 2, 3, 4], [1.0, 2.0, 3.0, 4.0, 0.0])
    assert tree.total == 10.0
    values = [0.0, 0.99, 1.0, 2.5, 3.0, 5.99, 6.0, 9.99]
    np.testing.assert_array_equal(tree.find(values), [0, 0, 1, 1, 2, 2, 3, 3])
    tree.set_one(4, 5.0)
    assert tree.total == 15.0 and tree.find([14.9])[0] == 4
    tree.set([1, 1], [7.0, 0.5])  # repeated index: the last value wins
    assert tree.total == pytest.approx(13.5)


def test_prioritized_sampling_frequencies_follow_priorities():
    """Chi-square goodness of fit: sampled counts ∝ p_i^alpha (Schaul et al. 2016, eq. 1)."""
    n, alpha = 20, 0.7
    replay = PrioritizedReplay(32, 1, alpha=alpha, beta=0.5)
    _fill(replay, n, obs_dim=1)
    td_errors = np.linspace(0.05, 3.0, n)
    replay.update_priorities(np.arange(n), td_errors)
    expected_p = (td_errors + replay.eps) ** alpha
    expected_p /= expected_p.sum()
    rng = np.random.default_rng(123)
    counts = np.zeros(n)
    draws = 0
    for _ in range(200):
        batch = replay.sample(100, rng)
        counts += np.bincount(batch["indices"], minlength=32)[:n]
        draws += 100
    assert counts.sum() == draws  # never an empty slot
    chi2 = float(((counts - draws * expected_p) ** 2 / (draws * expected_p)).sum())
    assert chi2 < 19 + 6 * np.sqrt(2 * 19), f"chi-square {chi2:.1f} with 19 degrees of freedom"
    # a wrong tree (uniform sampling) would fail the same test by far
    uniform_chi2 = float(((draws / n - draws * expected_p) ** 2 / (draws * expected_p)).sum())
    assert uniform_chi2 > 1000


def test_prioritized_weights_and_beta_annealing():
    replay = PrioritizedReplay(8, 1, alpha=1.0, beta=0.4, beta_steps=100)
    _fill(replay, 4, obs_dim=1)
    assert replay.beta == pytest.approx(0.4 + 0.6 * 4 / 100)
    batch = replay.sample(4, np.random.default_rng(0))
    np.testing.assert_allclose(batch["weights"], 1.0)  # equal (max) priorities: equal weights
    replay.update_priorities([0, 1, 2, 3], [1.0, 1.0, 1.0, 3.0])
    assert replay.max_priority == pytest.approx(3.0 + replay.eps)
    batch = replay.sample(64, np.random.default_rng(1))
    p = replay.tree[batch["indices"]] / replay.tree.total
    w = (4 * p) ** -replay.beta
    np.testing.assert_allclose(batch["weights"], w / w.max(), rtol=1e-6)
    assert batch["weights"].dtype == np.float32 and batch["weights"].max() == 1.0
    assert batch["weights"][batch["indices"] == 3].max() < 1.0  # the frequent one is down-weighted
    _fill(replay, 200, obs_dim=1)
    assert replay.beta == 1.0
    # a new transition enters with the largest priority so far
    assert replay.tree[(replay.pos - 1) % 8] == pytest.approx(replay.max_priority)


def test_n_step_collision_replay_routes_replay_buffers_transitions_by_their_window():
    """The same n-step transitions as ReplayBuffer(n_step=3); those reaching the collision are apart."""
    gamma = 0.9
    replay = CollisionReplay(100, 1, collision_reward=-10.0, n_step=3, gamma=gamma)
    plain = ReplayBuffer(100, 1, n_step=3, gamma=gamma)
    episodes = [[-0.1] * 6 + [-10.0], [-0.1] * 5, [-0.1, -10.0]]  # collision, time limit, early collision
    t = 0
    for rewards in episodes:
        for k, reward in enumerate(rewards):
            last = k == len(rewards) - 1
            collided = reward == -10.0
            step = (np.array([t]), t % 4, reward, np.array([t + 1]), last and collided, last and not collided)
            replay.add(*step)
            plain.add(*step)
            t += 1
    assert len(replay) == len(plain) == 14
    # collisions: the last 3 of the first episode and both of the third
    collided = sorted(replay.collisions.obs[: len(replay.collisions), 0].tolist())
    assert collided == [4.0, 5.0, 6.0, 12.0, 13.0]
    for ring in (replay.regular, replay.collisions):
        for i in range(len(ring)):
            j = int(np.flatnonzero(plain.obs[: len(plain), 0] == ring.obs[i, 0])[0])
            for name in ("actions", "rewards", "next_obs", "terminated", "discount"):
                np.testing.assert_array_equal(getattr(ring, name)[i], getattr(plain, name)[j])
    np.testing.assert_allclose(replay.collisions.rewards[:3], [-0.1 - 0.09 - 8.1, -0.1 - 9.0, -10.0],
                               rtol=1e-6)
    batch = replay.sample(8, np.random.default_rng(0))
    assert "discount" in batch and batch["collision"].sum() == min(replay.collision_batch, 8)
