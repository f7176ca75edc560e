"""Linear TD control: hand steps, gradient form, SARSA(λ), one-hot ≡ tabular, Mountain Car, files."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlnav_edu.agents import ALGORITHMS, load_agent
from rlnav_edu.agents.linear import (
    LinearQLearning,
    LinearSarsa,
    action_values,
    linear_q_learning_update,
    linear_sarsa_lambda_update,
    linear_sarsa_update,
)
from rlnav_edu.agents.tabular import QLearning, Sarsa
from rlnav_edu.experiments import train
from rlnav_edu.features import RBF, OneHot, TileCoder


# ----------------------------------------------------------------- hand-computed steps
def test_sparse_sarsa_step_by_hand():
    w = np.zeros((2, 5))
    delta = linear_sarsa_update(w, np.array([0, 2]), 1, -1.0, np.array([3, 4]), 0, True, 0.5, 1.0)
    assert delta == -1.0
    expected = np.zeros((2, 5))
    expected[1, [0, 2]] = -0.5
    np.testing.assert_array_equal(w, expected)
    # bootstrap: q(s', a'=1) = w[1,0] + w[1,2] = -1; q(s, a=1) = w[1,0] + w[1,1] = -0.5
    delta = linear_sarsa_update(w, np.array([0, 1]), 1, -1.0, np.array([0, 2]), 1, False, 0.5, 0.9)
    assert delta == pytest.approx(-1.0 + 0.9 * -1.0 - (-0.5))
    assert w[1, 0] == pytest.approx(-0.5 + 0.5 * delta) and w[1, 1] == pytest.approx(0.5 * delta)
    assert w[0].tolist() == [0.0] * 5


def test_q_learning_step_uses_the_max_by_hand():
    w = np.array([[1.0, 0.0, 2.0], [0.0, 3.0, -1.0]])
    phi_next = np.array([1, 2])  # q(s', 0) = 2, q(s', 1) = 2
    w[0, 1] = 0.5  # q(s', 0) = 2.5
    delta = linear_q_learning_update(w, np.array([0]), 1, 1.0, phi_next, False, 0.1, 0.5)
    assert delta == pytest.approx(1.0 + 0.5 * 2.5 - 0.0)
    assert w[1, 0] == pytest.approx(0.1 * delta)
    w2 = np.zeros((2, 3))
    assert linear_q_learning_update(w2, np.array([2]), 0, 4.0, None, True, 0.25, 0.5) == 4.0
    assert w2[0, 2] == 1.0


def test_dense_features_by_hand():
    w = np.zeros((1, 3))
    phi = np.array([1.0, 0.5, 0.0])
    delta = linear_sarsa_update(w, phi, 0, 2.0, np.array([0.0, 0.0, 1.0]), 0, False, 0.1, 1.0)
    assert delta == 2.0
    np.testing.assert_allclose(w, [[0.2, 0.1, 0.0]])


def _q(w, phi, a):
    return float(w[a] @ phi)


@pytest.mark.parametrize("rule", ["sarsa", "q"])
def test_update_is_alpha_delta_gradient_on_random_dense_cases(rule):
    """Δw = α δ ∇_w q̂(S, A, w), with ∇ checked by central differences (float64)."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        n_actions, n_features = rng.integers(1, 5), rng.integers(1, 9)
        w = rng.normal(size=(n_actions, n_features))
        phi_s, phi_next = rng.normal(size=n_features), rng.normal(size=n_features)
        a, a_next = int(rng.integers(n_actions)), int(rng.integers(n_actions))
        r, alpha, gamma = rng.normal(), rng.uniform(0.01, 1), rng.uniform(0, 1)
        terminated = bool(rng.random() < 0.3)
        before = w.copy()
        next_value = 0.0 if terminated else (
            gamma * _q(before, phi_next, a_next) if rule == "sarsa"
            else gamma * max(_q(before, phi_next, b) for b in range(n_actions)))
        expected_delta = r + next_value - _q(before, phi_s, a)
        if rule == "sarsa":
            delta = linear_sarsa_update(w, phi_s, a, r, phi_next, a_next, terminated, alpha, gamma)
        else:
            delta = linear_q_learning_update(w, phi_s, a, r, phi_next, terminated, alpha, gamma)
        assert delta == pytest.approx(expected_delta, rel=1e-12, abs=1e-12)
        gradient = np.zeros_like(w)
        h = 1e-6
        for index in np.ndindex(w.shape):
            plus, minus = before.copy(), before.copy()
            plus[index] += h
            minus[index] -= h
            gradient[index] = (_q(plus, phi_s, a) - _q(minus, phi_s, a)) / (2 * h)
        np.testing.assert_allclose(w - before, alpha * delta * gradient, rtol=1e-6, atol=1e-9)


def test_sparse_equals_dense_binary_and_repeated_indices_count_twice():
    rng = np.random.default_rng(5)
    w_sparse = rng.normal(size=(3, 10))
    w_dense = w_sparse.copy()
    active, active_next = np.array([1, 4, 7]), np.array([0, 4, 9])
    dense, dense_next = np.zeros(10), np.zeros(10)
    dense[active], dense_next[active_next] = 1.0, 1.0
    d1 = linear_sarsa_update(w_sparse, active, 2, 0.3, active_next, 1, False, 0.2, 0.9)
    d2 = linear_sarsa_update(w_dense, dense, 2, 0.3, dense_next, 1, False, 0.2, 0.9)
    assert d1 == pytest.approx(d2)
    np.testing.assert_allclose(w_sparse, w_dense)
    w = np.zeros((1, 3))
    linear_sarsa_update(w, np.array([1, 1]), 0, 1.0, None, None, True, 0.5, 1.0)
    assert w.tolist() == [[0.0, 1.0, 0.0]]  # φ_1 = 2: Δw_1 = α δ · 2


def test_action_values_sparse_and_dense():
    w = np.arange(12.0).reshape(3, 4)
    np.testing.assert_array_equal(action_values(w, np.array([0, 3])), [3.0, 11.0, 19.0])
    np.testing.assert_array_equal(action_values(w, np.array([1.0, 0.0, 0.0, 0.5])), [1.5, 7.5, 13.5])


# --------------------------------------------------------------------- SARSA(λ)
def test_sarsa_lambda_zero_equals_one_step_sarsa():
    rng = np.random.default_rng(8)
    w1 = rng.normal(size=(2, 6))
    w2, z = w1.copy(), np.zeros((2, 6))
    for _ in range(20):
        phi, phi_next = rng.choice(6, 2, replace=False), rng.choice(6, 2, replace=False)
        a, a_next, r = int(rng.integers(2)), int(rng.integers(2)), rng.normal()
        d1 = linear_sarsa_update(w1, phi, a, r, phi_next, a_next, False, 0.1, 0.9)
        d2 = linear_sarsa_lambda_update(w2, z, phi, a, r, phi_next, a_next, False, 0.1, 0.9, 0.0)
        assert d1 == d2
    np.testing.assert_array_equal(w1, w2)


def test_accumulating_and_replacing_traces_by_hand():
    for eligibility, expected_z in (("accumulating", 1.5), ("replacing", 1.0)):
        w, z = np.zeros((1, 2)), np.zeros((1, 2))
        # step 1 in feature 0 (r = 0, next value 0): z = [1, 0], no change to w
        linear_sarsa_lambda_update(w, z, np.array([0]), 0, 0.0, np.array([0]), 0, False, 0.5, 1.0, 0.5,
                                   eligibility)
        assert z.tolist() == [[1.0, 0.0]] and w.tolist() == [[0.0, 0.0]]
        # step 2 in feature 0 again, terminal reward 1: z = γλ·1 + 1 (accumulating) or 1 (replacing)
        delta = linear_sarsa_lambda_update(w, z, np.array([0]), 0, 1.0, None, None, True, 0.5, 1.0, 0.5,
                                           eligibility)
        assert delta == 1.0 and z[0, 0] == expected_z
        assert w[0, 0] == 0.5 * expected_z


def test_sarsa_lambda_spreads_credit_backwards():
    """Three-state chain, reward 1 at the end: λ = 1 credits every visited feature at once."""
    w, z = np.zeros((1, 3)), np.zeros((1, 3))
    for s in (0, 1):
        linear_sarsa_lambda_update(w, z, np.array([s]), 0, 0.0, np.array([s + 1]), 0, False, 0.5, 0.9, 1.0)
    linear_sarsa_lambda_update(w, z, np.array([2]), 0, 1.0, None, None, True, 0.5, 0.9, 1.0)
    np.testing.assert_allclose(w, [[0.5 * 0.81, 0.5 * 0.9, 0.5]])


def test_sarsa_lambda_agent_learns_mountain_car_quickly():
    env = gym.make("MountainCar-v0", max_episode_steps=5_000)
    coder = TileCoder.from_space(env.observation_space, n_tilings=8, tiles_per_dim=8)
    agent = LinearSarsa(coder, 3, alpha=0.5 / 8, lam=0.9, eligibility="replacing", seed=0)
    frame = train(agent, env, 10, seed=0)
    assert frame["length"].iloc[-3:].mean() < 400
    assert np.count_nonzero(agent.w) > 0


# -------------------------------------------------------------- one-hot ≡ tabular
@pytest.mark.parametrize("linear_cls, tabular_cls", [(LinearSarsa, Sarsa), (LinearQLearning, QLearning)])
def test_linear_on_one_hot_equals_tabular_step_for_step(linear_cls, tabular_cls):
    returns = {}
    agents = {}
    for kind in ("linear", "tabular"):
        env = gym.make("CliffWalking-v1", max_episode_steps=60)  # truncations exercise bootstrapping
        if kind == "linear":
            agent = linear_cls(OneHot(48), 4, alpha=0.5, gamma=0.95, epsilon=0.1, seed=3)
        else:
            agent = tabular_cls(48, 4, alpha=0.5, gamma=0.95, epsilon=0.1, seed=3)
        frame = train(agent, env, 150, seed=1)
        returns[kind], agents[kind] = frame["return"].tolist(), agent
    assert returns["linear"] == returns["tabular"]
    np.testing.assert_array_equal(agents["linear"].w.T, agents["tabular"].Q)
    assert agents["linear"].rng.bit_generator.state == agents["tabular"].rng.bit_generator.state
    assert len(set(returns["linear"])) > 5  # it really learned something, episodes differ


# ---------------------------------------------------------------------- agents
def test_protocol_truncation_bootstraps_termination_does_not():
    coder = OneHot(2)
    for terminated, expected in ((True, -1.0), (False, -1.0 + 1.0 * 3.0)):
        agent = LinearSarsa(coder, 1, alpha=1.0, gamma=1.0, seed=0)
        agent.w[0, 1] = 3.0
        agent.start(0)
        agent.end(-1.0, 1, terminated)
        assert agent.w[0, 0] == expected
        assert agent.episodes == 1


def test_greedy_breaks_ties_at_random_and_follows_weights():
    agent = LinearSarsa(OneHot(3), 4, alpha=0.1, seed=0)
    assert {agent.greedy(0) for _ in range(100)} == {0, 1, 2, 3}
    agent.w[2, 1] = 1.0
    assert {agent.greedy(1) for _ in range(20)} == {2}
    np.testing.assert_array_equal(agent.q_values(1), [0.0, 0.0, 1.0, 0.0])


def test_dense_features_agent_runs():
    env = gym.make("MountainCar-v0", max_episode_steps=300)
    rbf = RBF.from_space(env.observation_space, centres_per_dim=5)
    agent = LinearQLearning(rbf, 3, alpha=0.05, epsilon=0.1, seed=2)
    frame = train(agent, env, 2, seed=0)
    assert len(frame) == 2 and np.isfinite(agent.w).all() and np.count_nonzero(agent.w) > 0


@pytest.mark.parametrize("cls, kwargs", [(LinearSarsa, {"lam": 0.8, "eligibility": "replacing"}),
                                         (LinearQLearning, {})])
def test_save_load_round_trip_keeps_features_and_weights(tmp_path, cls, kwargs):
    env = gym.make("MountainCar-v0", max_episode_steps=200)
    coder = TileCoder.from_space(env.observation_space, n_tilings=4, tiles_per_dim=5, size=512, seed=9)
    agent = cls(coder, 3, alpha=0.1, gamma=0.99, epsilon=0.05, seed=1, **kwargs)
    train(agent, env, 2, seed=0)
    path = agent.save(tmp_path / "agent")
    assert path.suffix == ".npz"
    loaded = load_agent(path, seed=4)
    assert type(loaded) is cls and ALGORITHMS[cls.algo] is cls
    np.testing.assert_array_equal(loaded.w, agent.w)
    np.testing.assert_array_equal(loaded.features.offsets, coder.offsets)
    assert loaded.features.size == 512 and loaded.episodes == 2 and loaded.gamma == 0.99
    for obs in np.random.default_rng(0).uniform([-1.2, -0.07], [0.6, 0.07], (20, 2)):
        np.testing.assert_array_equal(loaded.q_values(obs), agent.q_values(obs))
    if cls is LinearSarsa:
        assert loaded.lam == 0.8 and loaded.eligibility == "replacing"
    other = LinearQLearning if cls is LinearSarsa else LinearSarsa
    with pytest.raises(ValueError, match=f"holds a '{cls.algo}' agent, expected a '{other.algo}'"):
        other.load(path)


def test_load_rejects_weights_of_the_wrong_shape(tmp_path):
    from rlnav_edu.agents.base import save_npz

    agent = LinearSarsa(OneHot(4), 2, alpha=0.1)
    path = save_npz(tmp_path / "bad.npz", "linear-sarsa", agent.config(), {"w": np.zeros((2, 5))})
    with pytest.raises(ValueError, match=r"weights have shape \(2, 5\), expected \(2, 4\)"):
        LinearSarsa.load(path)
    path = save_npz(tmp_path / "bad2.npz", "linear-sarsa", {**agent.config(), "features": {"kind": "X"}},
                    {"w": np.zeros((2, 4))})
    with pytest.raises(ValueError, match="cannot rebuild the feature map"):
        LinearSarsa.load(path)


# ---------------------------------------------------------------------- errors
def test_bad_inputs_give_clear_errors():
    w = np.zeros((2, 4))
    with pytest.raises(ValueError, match=r"phi_s holds active indices outside \[0, 4\)"):
        linear_sarsa_update(w, np.array([0, 4]), 0, 0.0, np.array([1]), 0, False, 0.1, 1.0)
    with pytest.raises(ValueError, match="outside"):
        linear_sarsa_update(w, np.array([-1]), 0, 0.0, np.array([1]), 0, False, 0.1, 1.0)
    with pytest.raises(ValueError, match=r"phi_next is a dense feature vector of length 3, expected "
                                         r"n_features = 4"):
        linear_q_learning_update(w, np.zeros(4), 0, 0.0, np.zeros(3), False, 0.1, 1.0)
    with pytest.raises(ValueError, match=r"a must be an action in \[0, 2\), got 2"):
        linear_sarsa_update(w, np.array([0]), 2, 0.0, np.array([1]), 0, False, 0.1, 1.0)
    with pytest.raises(ValueError, match=r"a_next must be an action"):
        linear_sarsa_update(w, np.array([0]), 0, 0.0, np.array([1]), None, False, 0.1, 1.0)
    with pytest.raises(TypeError, match="weights w must be a float ndarray"):
        linear_sarsa_update(np.zeros(4), np.array([0]), 0, 0.0, None, None, True, 0.1, 1.0)
    with pytest.raises(TypeError, match="integer array of active indices or a float vector"):
        linear_sarsa_update(w, np.array(["a"]), 0, 0.0, None, None, True, 0.1, 1.0)
    with pytest.raises(ValueError, match="replacing traces are defined for binary features"):
        linear_sarsa_lambda_update(w, np.zeros_like(w), np.zeros(4), 0, 0.0, None, None, True, 0.1, 1.0,
                                   0.5, "replacing")
    with pytest.raises(ValueError, match="eligibility must be one of"):
        linear_sarsa_lambda_update(w, np.zeros_like(w), np.array([0]), 0, 0.0, None, None, True, 0.1,
                                   1.0, 0.5, "dutch")
    with pytest.raises(ValueError, match="trace z must be an ndarray of the weights' shape"):
        linear_sarsa_lambda_update(w, np.zeros(3), np.array([0]), 0, 0.0, None, None, True, 0.1, 1.0, 0.5)
    with pytest.raises(TypeError, match="features must be a feature map"):
        LinearSarsa(object(), 2, alpha=0.1)
    with pytest.raises(ValueError, match="n_actions must be a positive integer"):
        LinearSarsa(OneHot(2), 0, alpha=0.1)
    with pytest.raises(ValueError, match="gamma must be in"):
        LinearSarsa(OneHot(2), 2, alpha=0.1, gamma=1.5)
    with pytest.raises(ValueError, match="replacing traces need binary"):
        LinearSarsa(RBF([0], [1]), 2, alpha=0.1, lam=0.5, eligibility="replacing")
    coder = TileCoder([0.0, 0.0], [1.0, 1.0])
    agent = LinearSarsa(coder, 2, alpha=0.1)
    with pytest.raises(ValueError, match=r"TileCoder expected an observation of shape \(2,\)"):
        agent.start(np.zeros(3))


# -------------------------------------------------------------- Mountain Car (book)
@pytest.mark.slow
def test_mountain_car_sarsa_reaches_book_performance():
    """Sutton & Barto Fig. 10.2 setting: 8 tilings of 8 x 8, α = 0.5/8, ε = 0, γ = 1.

    The book averages 100 runs; 3 seeds here (≈ 0.5 s each). Measured: mean steps of
    episodes 91–100 ≈ 130–135 per seed; mean over all 100 episodes ≈ 205–215.
    """
    late = []
    for seed in range(3):
        env = gym.make("MountainCar-v0", max_episode_steps=10_000)
        coder = TileCoder.from_space(env.observation_space, n_tilings=8, tiles_per_dim=8)
        agent = LinearSarsa(coder, 3, alpha=0.5 / 8, gamma=1.0, epsilon=0.0, seed=seed)
        lengths = train(agent, env, 100, seed=seed)["length"].to_numpy()
        assert lengths[:5].mean() > 300  # it starts far from solved
        assert lengths.mean() < 300
        late.append(lengths[90:].mean())
    assert max(late) < 200, late
    assert np.mean(late) < 180, late


# ------------------------------------------------------------ factory and CLI
def test_builders_pick_features_and_per_world_defaults():
    from rlnav_edu.factory import make_agent, make_world

    car = make_agent("linear-sarsa", make_world("mountain-car"), 0)
    assert isinstance(car, LinearSarsa) and isinstance(car.features, TileCoder)
    assert (car.features.n_tilings, car.features.tiles_per_dim, car.features.size) == (8, 8, None)
    assert (car.alpha, car.gamma, car.epsilon) == (0.5 / 8, 1.0, 0.0)
    custom = make_agent("linear-q", make_world("mountain-car"), 0, tilings=4, tiles=5, hash_size=64,
                        alpha=0.1)
    assert isinstance(custom, LinearQLearning) and custom.features.n_features == 64 and custom.alpha == 0.1
    cliff = make_agent("linear-q", make_world("cliff"), 0)
    assert isinstance(cliff.features, OneHot) and cliff.features.n_features == 48
    robot = make_agent("linear-sarsa", make_world("nav-sectors"), 0)
    assert robot.features.tiles_per_dim == 2 and (robot.gamma, robot.epsilon) == (0.99, 0.1)
    robot_big = make_agent("linear-sarsa", make_world("nav-sectors"), 0, tiles=6)
    assert robot_big.features.size == 2**16  # 8 * 7^7 tiles would not fit: hashed


def test_builders_reject_what_they_cannot_handle():
    from rlnav_edu.factory import make_agent, make_world

    with pytest.raises(ValueError, match=r"option\(s\) --tilings apply only to Box observations"):
        make_agent("linear-sarsa", make_world("cliff"), 0, tilings=4)
    with pytest.raises(ValueError, match="unbounded observation space"):
        make_agent("linear-q", gym.make("CartPole-v1"), 0)
    with pytest.raises(ValueError, match="option 'tilings' does not apply to algorithm 'sarsa'"):
        make_agent("sarsa", make_world("cliff"), 0, tilings=4)
    with pytest.raises(ValueError, match="--tiles must be a positive integer"):
        make_agent("linear-sarsa", make_world("mountain-car"), 0, tiles=0)


def test_cli_trains_and_evaluates_a_linear_agent(tmp_path, capsys):
    from rlnav_edu.cli import main

    out = tmp_path / "run"
    assert main(["train", "--world", "mountain-car", "--algo", "linear-sarsa", "--episodes", "3",
                 "--tilings", "4", "--out", str(out)]) == 0
    assert "trained linear-sarsa on MountainCar-v0 for 3 episodes" in capsys.readouterr().out
    agent = load_agent(out / "agent.npz")
    assert isinstance(agent, LinearSarsa) and agent.features.n_tilings == 4
    assert main(["eval", "--world", "mountain-car", "--agent", str(out / "agent.npz"), "--episodes", "1",
                 "--out", str(tmp_path / "eval")]) == 0
    assert main(["eval", "--world", "cliff", "--agent", str(out / "agent.npz"), "--episodes", "1",
                 "--out", str(tmp_path / "bad")]) == 2
    assert "agent has 3 actions" in capsys.readouterr().err
    assert main(["train", "--world", "cliff", "--algo", "linear-q", "--tiles", "3", "--episodes", "1",
                 "--out", str(tmp_path / "bad2")]) == 2
    assert not (tmp_path / "bad").exists() and not (tmp_path / "bad2").exists()
