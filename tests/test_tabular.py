"""Tabular TD control: hand-computed updates, protocol, files, and the book's results."""

from __future__ import annotations

import zipfile

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the rlnav_edu/ worlds)
from rlnav_edu.agents import ALGORITHMS, DoubleQLearning, ExpectedSarsa, QLearning, Sarsa, load_agent
from rlnav_edu.agents.policies import epsilon_greedy, epsilon_greedy_probabilities
from rlnav_edu.agents.schedules import linear
from rlnav_edu.agents.tabular import (
    Transition,
    double_q_update,
    expected_sarsa_update,
    q_learning_update,
    sarsa_update,
)
from rlnav_edu.experiments import evaluate, greedy_rollout, train
from rlnav_edu.planning import policy_evaluation, value_iteration

AGENTS = [QLearning, Sarsa, ExpectedSarsa, DoubleQLearning]


class FixedCoin:
    """A stand-in generator whose ``random()`` returns fixed values (to force a branch)."""

    def __init__(self, *values: float) -> None:
        self.values = list(values)

    def random(self) -> float:
        return self.values.pop(0)

    def integers(self, n):  # a tie would draw here; the cases below have none
        raise AssertionError("no tie-break draw expected")


def table() -> np.ndarray:
    Q = np.zeros((3, 2))
    Q[2] = [1.0, 3.0]
    return Q


# ============================================================ update rules
class TestQLearningUpdate:
    def test_non_terminal_bootstraps_from_the_max(self):
        Q = table()
        td_error = q_learning_update(Q, 0, 1, -1.0, 2, False, alpha=0.5, gamma=0.9)
        assert td_error == pytest.approx(-1.0 + 0.9 * 3.0)  # target 1.7, Q was 0
        assert Q[0, 1] == pytest.approx(0.85)
        assert np.allclose(Q, [[0, 0.85], [0, 0], [1, 3]])  # nothing else changed

    def test_terminal_does_not_bootstrap(self):
        Q = table()
        td_error = q_learning_update(Q, 0, 1, -1.0, 2, True, alpha=0.5, gamma=0.9)
        assert td_error == -1.0
        assert Q[0, 1] == -0.5

    def test_the_book_cliff_step(self):
        Q = np.zeros((48, 4))  # Q = 0, r = -1, alpha = 0.5 => -0.5
        assert q_learning_update(Q, 36, 0, -1.0, 24, False, 0.5, 1.0) == -1.0
        assert Q[36, 0] == -0.5 and np.count_nonzero(Q) == 1

    def test_self_loop_uses_the_old_value(self):
        Q = np.array([[2.0, 4.0]])
        td_error = q_learning_update(Q, 0, 1, 1.0, 0, False, alpha=0.5, gamma=0.5)
        assert td_error == pytest.approx(1.0 + 0.5 * 4.0 - 4.0)
        assert Q[0, 1] == pytest.approx(4.0 - 0.5)


class TestSarsaUpdate:
    def test_non_terminal_uses_the_next_action(self):
        Q = table()
        td_error = sarsa_update(Q, 0, 1, -1.0, 2, 0, False, alpha=0.5, gamma=0.9)
        assert td_error == pytest.approx(-1.0 + 0.9 * 1.0)
        assert Q[0, 1] == pytest.approx(-0.05)

    def test_terminal_ignores_the_next_action(self):
        Q = table()
        assert sarsa_update(Q, 1, 0, 5.0, 2, None, True, alpha=0.1, gamma=0.9) == 5.0
        assert Q[1, 0] == pytest.approx(0.5)


class TestExpectedSarsaUpdate:
    def test_non_terminal_expectation_under_epsilon_greedy(self):
        Q = table()
        td_error = expected_sarsa_update(Q, 0, 0, -1.0, 2, False, alpha=0.5, gamma=0.9, epsilon=0.2)
        expected = 0.2 * (1.0 + 3.0) / 2 + 0.8 * 3.0  # = 2.8
        assert td_error == pytest.approx(-1.0 + 0.9 * expected)
        assert Q[0, 0] == pytest.approx(0.5 * 1.52)

    def test_matches_the_policy_probabilities_with_ties(self):
        Q = np.array([[0.0, 0.0, 0.0], [2.0, 2.0, -1.0]])
        probabilities = epsilon_greedy_probabilities(Q[1], 0.3)
        target = 0.5 + 0.7 * float(probabilities @ Q[1])
        td_error = expected_sarsa_update(Q, 0, 2, 0.5, 1, False, alpha=1.0, gamma=0.7, epsilon=0.3)
        assert td_error == pytest.approx(target)
        assert Q[0, 2] == pytest.approx(target)

    def test_epsilon_zero_is_q_learning(self):
        Q1, Q2 = table(), table()
        a = expected_sarsa_update(Q1, 0, 1, -1.0, 2, False, 0.5, 0.9, epsilon=0.0)
        b = q_learning_update(Q2, 0, 1, -1.0, 2, False, 0.5, 0.9)
        assert a == b and np.array_equal(Q1, Q2)

    def test_terminal(self):
        Q = table()
        assert expected_sarsa_update(Q, 0, 0, 2.0, 2, True, 0.25, 0.9, 0.1) == 2.0
        assert Q[0, 0] == 0.5


class TestDoubleQUpdate:
    def setup_method(self):
        self.Q1 = np.zeros((3, 2))
        self.Q2 = np.zeros((3, 2))
        self.Q1[2] = [1.0, 3.0]  # Q1 prefers action 1
        self.Q2[2] = [5.0, 0.0]  # Q2 prefers action 0

    def test_heads_updates_q1_with_q2_evaluating_q1s_choice(self):
        td_error = double_q_update(self.Q1, self.Q2, 0, 0, -1.0, 2, False, 0.5, 0.9, FixedCoin(0.3))
        assert td_error == pytest.approx(-1.0 + 0.9 * 0.0)  # Q2(s', argmax Q1) = Q2(2, 1) = 0
        assert self.Q1[0, 0] == -0.5 and self.Q2[0, 0] == 0.0

    def test_tails_updates_q2_with_q1_evaluating_q2s_choice(self):
        td_error = double_q_update(self.Q1, self.Q2, 0, 0, -1.0, 2, False, 0.5, 0.9, FixedCoin(0.7))
        assert td_error == pytest.approx(-1.0 + 0.9 * 1.0)  # Q1(s', argmax Q2) = Q1(2, 0) = 1
        assert self.Q2[0, 0] == pytest.approx(-0.05) and self.Q1[0, 0] == 0.0

    def test_terminal(self):
        assert double_q_update(self.Q1, self.Q2, 1, 1, 4.0, 2, True, 0.5, 0.9, FixedCoin(0.1)) == 4.0
        assert self.Q1[1, 1] == 2.0

    def test_tie_break_in_the_target_uses_the_generator(self):
        Q1, Q2 = np.zeros((2, 2)), np.zeros((2, 2))
        Q2[1] = [0.0, 10.0]  # Q1's row ties: the target is 0 or 10 depending on the tie-break
        targets = set()
        rng = np.random.default_rng(0)
        for _ in range(40):
            a, b = Q1.copy(), Q2.copy()
            heads = rng.bit_generator.state
            probe = np.random.Generator(np.random.PCG64())
            probe.bit_generator.state = heads
            if probe.random() < 0.5:
                targets.add(double_q_update(a, b, 0, 0, 0.0, 1, False, 1.0, 1.0, rng))
            else:
                double_q_update(a, b, 0, 0, 0.0, 1, False, 1.0, 1.0, rng)
        assert targets == {0.0, 10.0}


# ============================================================ agents
class OneStateWorld(gym.Env):
    """One state, two actions. ``quit`` (0): +1 and terminate. ``stay`` (1): +0.5, stay.

    With gamma = 0.9, Q*(stay) = 0.5 + 0.9 V* = 5 > Q*(quit) = 1, but only an agent
    that bootstraps through the time limit (truncation) can see it: a learner that
    treats the truncation as termination believes Q(stay) = 0.5 < 1.
    """

    observation_space = gym.spaces.Discrete(1)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        if action == 0:
            return 0, 1.0, True, False, {}
        return 0, 0.5, False, False, {}


class TruncationAsTermination(gym.Wrapper):
    """The classic bug: reports a time-limit truncation as a termination."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated or truncated, False, info


@pytest.mark.parametrize("cls", AGENTS)
def test_truncation_bootstraps(cls):
    env = gym.wrappers.TimeLimit(OneStateWorld(), max_episode_steps=1)
    agent = cls(1, 2, alpha=0.5, gamma=0.9, epsilon=0.5, seed=0)
    train(agent, env, 400, seed=0)
    assert agent.greedy(0) == 1
    assert agent.Q[0, 0] == pytest.approx(1.0)
    # Off-policy learners find Q*(stay) = 5; on-policy ones the eps-greedy policy's value,
    # 0.5 + 0.9 (0.75 Q(stay) + 0.25) => 2.23. Either way far above the 0.5 of the bug below.
    expected = 0.725 / 0.325 if cls in (Sarsa, ExpectedSarsa) else 5.0
    assert agent.Q[0, 1] == pytest.approx(expected, rel=0.25)
    buggy = cls(1, 2, alpha=0.5, gamma=0.9, epsilon=0.5, seed=0)
    train(buggy, TruncationAsTermination(env), 400, seed=0)
    assert buggy.greedy(0) == 0  # the same learner, fooled: the test can fail


@pytest.mark.parametrize("cls", AGENTS)
def test_ties_broken_at_random_by_greedy_and_start(cls):
    agent = cls(5, 4, epsilon=0.0, seed=1)
    assert {agent.greedy(0) for _ in range(60)} == {0, 1, 2, 3}
    assert {agent.start(3) for _ in range(60)} == {0, 1, 2, 3}


@pytest.mark.parametrize("cls", AGENTS)
def test_unique_greedy_action_is_deterministic(cls):
    agent = cls(2, 3, epsilon=0.0, seed=1)
    table = agent.Q1 if cls is DoubleQLearning else agent.Q
    table[1, 2] = 1.0
    assert {agent.greedy(1) for _ in range(20)} == {2}
    assert {agent.start(1) for _ in range(20)} == {2}


@pytest.mark.parametrize("cls", AGENTS)
def test_same_seed_same_results(cls):
    frames, tables = [], []
    for _ in range(2):
        env = gym.make("rlnav_edu/CliffWalking-v0")
        agent = cls(48, 4, seed=7)
        frames.append(train(agent, env, 30, seed=3))
        tables.append(agent.Q.copy())
    assert frames[0].equals(frames[1])
    assert np.array_equal(tables[0], tables[1])
    env = gym.make("rlnav_edu/CliffWalking-v0")
    other = cls(48, 4, seed=8)
    assert not train(other, env, 30, seed=3)["return"].equals(frames[0]["return"])


def test_constructor_defaults_and_public_tables():
    agent = QLearning(48, 4)
    assert (agent.alpha, agent.gamma, agent.epsilon, agent.seed) == (0.5, 1.0, 0.1, None)
    assert agent.Q.shape == (48, 4) and agent.Q.dtype == np.float64 and not agent.Q.any()
    double = DoubleQLearning(3, 2, seed=0)
    double.Q1[0] = [1.0, 3.0]
    double.Q2[0] = [3.0, 0.0]
    assert np.array_equal(double.Q[0], [2.0, 1.5])
    assert double.greedy(0) == 0  # acts on Q1 + Q2 = [4, 3]
    assert {cls.algo for cls in AGENTS} == {"q-learning", "sarsa", "expected-sarsa", "double-q"}
    assert all(ALGORITHMS[cls.algo] is cls for cls in AGENTS)


@pytest.mark.parametrize("bad", [{"n_states": 0}, {"n_actions": 2.5}, {"gamma": 1.5}, {"alpha": "big"},
                                 {"alpha": 2.0}, {"alpha": 0.0}, {"epsilon": -0.1}])
def test_constructor_errors(bad):
    kwargs = {"n_states": 3, "n_actions": 2, **bad}
    with pytest.raises((ValueError, TypeError)) as info:
        QLearning(**kwargs)
    assert next(iter(bad)) in str(info.value)


def test_sarsa_updates_toward_the_action_it_then_takes():
    agent = Sarsa(3, 2, alpha=1.0, gamma=1.0, epsilon=0.0, seed=0, trace=True)
    agent.Q[1] = [0.0, 2.0]
    assert agent.start(0) in (0, 1)
    a_next = agent.step(-1.0, 1)
    assert a_next == 1
    record = agent.trace[-1]
    assert record == Transition(0, record.a, -1.0, 1, 1, 1.0, 1.0)
    agent.end(3.0, 2, terminated=True)
    assert agent.trace[-1] == Transition(1, 1, 3.0, 2, None, 1.0, 3.0)
    assert agent.episodes == 1
    # a truncation bootstraps from an action drawn in s_next (never executed); the trace shows it
    agent.start(0)
    agent.end(0.0, 1, terminated=False)
    record = agent.trace[-1]
    assert record.a_next == 1 and record.target == pytest.approx(0.0 + 1.0 * 3.0)  # Q[1] = [0, 3] now


@pytest.mark.parametrize("cls", AGENTS)
def test_trace_targets_are_consistent(cls):
    env = gym.make("rlnav_edu/CliffWalking-v0")
    agent = cls(48, 4, seed=0, trace=True)
    frame = train(agent, env, 3, seed=0)
    assert len(agent.trace) == frame["length"].sum()
    for record in agent.trace:
        assert isinstance(record, Transition)
        assert np.isfinite(record.td_error) and np.isfinite(record.target)
    last = agent.trace[-1]
    assert last.a_next is None and last.target == last.r == -1.0  # the goal step: terminal


def test_schedules_are_evaluated_per_episode():
    env = gym.make("rlnav_edu/CliffWalking-v0")
    agent = QLearning(48, 4, alpha=linear(0.5, 0.1, 10), epsilon=linear(1.0, 0.0, 10), seed=0)
    assert (agent.current_alpha, agent.current_epsilon) == (0.5, 1.0)
    train(agent, env, 5, seed=0)
    assert agent.current_alpha == pytest.approx(0.3) and agent.current_epsilon == pytest.approx(0.5)
    train(agent, env, 10)
    assert agent.current_epsilon == 0.0


# ============================================================ files
@pytest.mark.parametrize("cls", AGENTS)
def test_save_load_round_trip(tmp_path, cls):
    env = gym.make("rlnav_edu/CliffWalking-v0")
    agent = cls(48, 4, alpha=0.3, gamma=0.95, epsilon=linear(0.5, 0.05, 100), seed=0)
    train(agent, env, 20, seed=0)
    path = agent.save(tmp_path / "agent.npz")
    assert path == tmp_path / "agent.npz" and path.is_file()
    with np.load(path, allow_pickle=False) as archive:
        assert str(archive["__algo__"]) == cls.algo
    loaded = cls.load(path, seed=5)
    assert type(loaded) is cls
    assert np.array_equal(loaded.Q, agent.Q)
    assert (loaded.alpha, loaded.gamma, loaded.epsilon) == (0.3, 0.95, agent.epsilon)
    assert loaded.episodes == 20 and loaded.current_epsilon == agent.current_epsilon
    assert type(load_agent(path)) is cls
    fresh = cls.load(path, seed=5)
    assert [loaded.greedy(s) for s in range(48)] == [fresh.greedy(s) for s in range(48)]


def test_save_appends_the_suffix(tmp_path):
    assert QLearning(2, 2).save(tmp_path / "agent").name == "agent.npz"


def test_load_wrong_algorithm_is_a_clear_error(tmp_path):
    path = Sarsa(4, 2, seed=0).save(tmp_path / "sarsa.npz")
    with pytest.raises(ValueError, match=r"holds a 'sarsa' agent, expected a 'q-learning' agent"):
        QLearning.load(path)


def test_load_errors_name_the_file(tmp_path):
    path = QLearning(4, 2, seed=0).save(tmp_path / "agent.npz")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match=r"truncated\.npz"):
        load_agent(truncated)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(ValueError, match=r"garbage\.npz.*not a readable agent file"):
        QLearning.load(garbage)
    with pytest.raises(FileNotFoundError, match=r"missing\.npz"):
        load_agent(tmp_path / "missing.npz")


def test_load_refuses_object_arrays(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, __format_version__=np.array(1), __algo__=np.array("q-learning"),
             __config__=np.array("{}"), Q=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ValueError, match="object arrays"):
        load_agent(path)


def test_load_refuses_wrong_shapes_and_unknown_algorithms(tmp_path):
    path = QLearning(4, 2, seed=0).save(tmp_path / "agent.npz")
    with zipfile.ZipFile(path) as archive:
        contents = {name.removesuffix(".npy"): np.load(archive.open(name)) for name in archive.namelist()}
    contents["Q"] = np.zeros((3, 2))
    np.savez(tmp_path / "shape.npz", **contents)
    with pytest.raises(ValueError, match=r"shape \(3, 2\), expected \(4, 2\)"):
        QLearning.load(tmp_path / "shape.npz")
    contents["__algo__"] = np.array("alphazero")
    np.savez(tmp_path / "unknown.npz", **contents)
    with pytest.raises(ValueError, match="unknown algorithm 'alphazero'"):
        load_agent(tmp_path / "unknown.npz")


# ============================================================ ground truth
@pytest.mark.parametrize("env_id, optimum", [("rlnav_edu/CliffWalking-v0", -13.0),
                                             ("rlnav_edu/WindyGridworld-v0", -15.0)])
def test_q_learning_greedy_policy_reaches_value_iteration_optimum(env_id, optimum):
    env = gym.make(env_id)
    V, _ = value_iteration(env.unwrapped.P, gamma=1.0)
    start = env.unwrapped.start_state
    assert V[start] == pytest.approx(optimum)  # the book's numbers (Examples 6.6 and 6.5)
    agent = QLearning(env.observation_space.n, 4, seed=0)
    train(agent, env, 300, seed=0)
    rollout = greedy_rollout(agent, env, seed=0)
    assert rollout["terminated"] and rollout["success"]
    assert rollout["return"] == V[start]
    assert agent.Q[start].max() == pytest.approx(V[start], abs=1e-6)


# ============================================================ the book's results (slow)
@pytest.mark.slow
def test_cliff_sarsa_safe_q_learning_optimal():
    """Example 6.6 / Figure 6.4: eps = 0.1, alpha = 0.5, 500 episodes, 10 seeds."""
    results = {}
    for cls in (Sarsa, QLearning):
        online, lengths, bumps = [], [], []
        for seed in range(10):
            env = gym.make("rlnav_edu/CliffWalking-v0")
            agent = cls(48, 4, alpha=0.5, epsilon=0.1, seed=seed)
            online.append(train(agent, env, 500, seed=seed)["return"].mean())
            rollout = greedy_rollout(agent, env, seed=seed)
            lengths.append(len(rollout["actions"]) if rollout["terminated"] else None)
            bumps.append(rollout["collisions"] > 0)
        results[cls.algo] = (np.array(online), lengths, bumps)
    sarsa, q_learning = results["sarsa"], results["q-learning"]
    # SARSA's online return is clearly above Q-learning's, seed by seed and on average.
    assert sarsa[0].mean() > q_learning[0].mean() + 10
    assert sarsa[0].min() > q_learning[0].max()
    # Q-learning's greedy path is the 13-step optimal one along the edge, for every seed.
    assert q_learning[1] == [13] * 10 and not any(q_learning[2])
    # SARSA's is the longer safe one (17 steps, two rows up) for most seeds; with a constant
    # alpha = 0.5 a few seeds end with a greedy policy that bumps a wall forever.
    safe = [length for length in sarsa[1] if length is not None]
    assert len(safe) >= 7 and all(length > 13 for length in safe)
    assert sum(sarsa[2]) == 10 - len(safe)


def maximization_bias(double: bool, runs: int, episodes: int = 100, n_b: int = 10, seed: int = 0):
    """Example 6.7: fraction of runs choosing left in A, per episode (eps = alpha = 0.1, gamma = 1)."""
    A, B, TERMINAL = 0, 1, 2
    left = np.zeros((runs, episodes))
    for run in range(runs):
        rng = np.random.default_rng([seed, run])
        Q1, Q2 = np.zeros((3, n_b)), np.zeros((3, n_b))
        for episode in range(episodes):
            s = A
            while True:
                n = 2 if s == A else n_b  # A: 0 = left, 1 = right; B: n_b actions
                values = Q1[s, :n] + Q2[s, :n] if double else Q1[s, :n]
                a = epsilon_greedy(values, 0.1, rng)
                if s == A:
                    left[run, episode] = a == 0
                    r, s_next, terminated = 0.0, (B if a == 0 else TERMINAL), a != 0
                else:
                    r, s_next, terminated = rng.normal(-0.1, 1.0), TERMINAL, True
                if double:
                    double_q_update(Q1, Q2, s, a, r, s_next, terminated, 0.1, 1.0, rng)
                else:
                    q_learning_update(Q1, s, a, r, s_next, terminated, 0.1, 1.0)
                if terminated:
                    break
                s = s_next
    return left.mean(axis=0)


@pytest.mark.slow
def test_double_q_learning_has_less_maximization_bias():
    """Example 6.7 / Figure 6.5: Q-learning goes left far more than the optimal 5%."""
    q_learning = maximization_bias(double=False, runs=200)
    double_q = maximization_bias(double=True, runs=200)
    assert q_learning[5:30].mean() > 0.6  # the bias: most runs prefer the bad left action
    assert double_q[5:30].mean() < q_learning[5:30].mean() - 0.3
    assert double_q[-20:].mean() < 0.2  # near the eps-greedy optimum of 5%
    assert double_q.mean() < q_learning.mean()


@pytest.mark.slow
def test_tabular_agent_on_gymnasium_frozen_lake():
    env = gym.make("FrozenLake-v1")  # slippery 4x4
    P = env.unwrapped.P
    V, _ = value_iteration(P, gamma=0.99)
    agent = QLearning(16, 4, alpha=linear(0.2, 0.02, 3000), gamma=0.99, epsilon=0.2, seed=0)
    frame = train(agent, env, 3000, seed=0)
    assert frame["success"].isna().all()  # gymnasium's FrozenLake does not report success
    policy = np.array([agent.greedy(s) for s in range(16)])
    V_policy = policy_evaluation(P, policy, gamma=0.99)
    assert V_policy[0] >= 0.9 * V[0]


@pytest.mark.slow
def test_tabular_agent_on_gymnasium_taxi_v4():
    env = gym.make("Taxi-v4")
    V, _ = value_iteration(env.unwrapped.P, gamma=1.0)
    optimum = float(env.unwrapped.initial_state_distrib @ V)
    agent = QLearning(500, 6, alpha=0.5, gamma=1.0, epsilon=0.1, seed=0)
    train(agent, env, 3000, seed=0)
    result = evaluate(agent, env, 200, seed=1)
    assert result["length"].max() < 30  # every greedy episode delivers the passenger
    assert result["return"].mean() == pytest.approx(optimum, abs=1.0)
