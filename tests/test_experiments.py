"""train / evaluate / compare: stopping rules, columns, seeds, executors (Dask included)."""

from __future__ import annotations

import concurrent.futures
import functools

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import rlnav_edu  # noqa: F401
from rlnav_edu.agents import QLearning
from rlnav_edu.experiments import (
    ComparisonInterrupted,
    compare,
    evaluate,
    greedy_rollout,
    summarize,
    time_limit,
    train,
)
from rlnav_edu.factory import agent_factory, make_agent
from rlnav_edu.stats import mean_ci


class Corridor(gym.Env):
    """States 0..length; action 1 moves right, 0 stays. Reaching ``length`` terminates.

    ``report`` chooses which info keys exist; a stay at state 0 is a "collision".
    """

    observation_space = gym.spaces.Discrete(6)
    action_space = gym.spaces.Discrete(2)

    def __init__(self, length: int = 3, report: bool = True):
        self.length = length
        self.report = report
        self.reset_seeds: list = []

    def _info(self, collision=False):
        if not self.report:
            return {}
        return {"is_success": self.s == self.length, "collision": collision}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.reset_seeds.append(seed)
        self.s = 0
        return self.s, self._info()

    def step(self, action):
        collision = action == 0 and self.s == 0
        self.s = min(self.s + int(action), self.length)
        return self.s, -1.0, self.s == self.length, False, self._info(collision)


class RecordingAgent:
    """Follows a fixed action list cyclically and records every protocol call."""

    algo = "recording"

    def __init__(self, actions=(1,)):
        self.actions = list(actions)
        self.calls: list = []
        self.t = 0
        self.rng = np.random.default_rng(0)

    def _act(self):
        action = self.actions[self.t % len(self.actions)]
        self.t += 1
        return action

    def start(self, obs):
        self.calls.append(("start", obs))
        return self._act()

    def step(self, reward, obs):
        self.calls.append(("step", reward, obs))
        return self._act()

    def end(self, reward, obs, terminated):
        self.calls.append(("end", reward, obs, terminated))

    def greedy(self, obs):
        self.calls.append(("greedy", obs))
        return self._act()


# ================================================================ train
def test_train_columns_and_dtypes():
    env = Corridor()
    frame = train(RecordingAgent(), env, 4, seed=11)
    assert list(frame.columns) == ["episode", "return", "length", "success", "collision", "seed"]
    assert frame["episode"].tolist() == [0, 1, 2, 3]
    assert frame["return"].tolist() == [-3.0] * 4 and frame["length"].tolist() == [3] * 4
    assert str(frame["success"].dtype) == "boolean" and frame["success"].all()
    assert frame["collision"].dtype == bool and not frame["collision"].any()
    assert str(frame["seed"].dtype) == "Int64" and (frame["seed"] == 11).all()


def test_seed_goes_to_the_first_reset_only_and_the_agent_generator_is_untouched():
    env = Corridor()
    agent = RecordingAgent()
    before = agent.rng.bit_generator.state
    train(agent, env, 3, seed=5)
    assert env.reset_seeds == [5, None, None]
    assert agent.rng.bit_generator.state == before


def test_protocol_calls_in_order():
    agent = RecordingAgent()
    train(agent, Corridor(length=2), 1)
    assert agent.calls == [("start", 0), ("step", -1.0, 1), ("end", -1.0, 2, True)]


def test_step_budget_ends_a_partial_episode_as_truncated():
    agent = RecordingAgent()
    frame = train(agent, Corridor(length=3), 10, steps=7)
    assert frame["length"].tolist() == [3, 3, 1]
    assert frame["length"].sum() == 7
    assert agent.calls[-1] == ("end", -1.0, 1, False)  # bootstrap: it was cut, not finished
    assert not frame["success"].iloc[-1]
    # episodes bound first
    assert len(train(RecordingAgent(), Corridor(), 2, steps=100)) == 2
    # steps only
    assert train(RecordingAgent(), Corridor(), steps=6)["length"].tolist() == [3, 3]


def test_train_argument_errors():
    with pytest.raises(ValueError, match="episodes=, steps= or both"):
        train(RecordingAgent(), Corridor())
    with pytest.raises(ValueError, match="episodes must be a non-negative integer"):
        train(RecordingAgent(), Corridor(), -1)
    assert train(RecordingAgent(), Corridor(), 0).empty


def test_success_is_missing_where_the_env_does_not_report_it():
    frame = train(RecordingAgent(), Corridor(report=False), 2)
    assert frame["success"].isna().all() and str(frame["success"].dtype) == "boolean"
    assert not frame["collision"].any()
    gym_frame = train(QLearning(48, 4, seed=0), gym.make("CliffWalking-v1"), 2, seed=0)
    assert gym_frame["success"].isna().all()
    ours = train(QLearning(48, 4, seed=0), gym.make("rlnav_edu/CliffWalking-v0"), 2, seed=0)
    assert ours["success"].notna().all()


def test_collision_is_any_step_of_the_episode():
    frame = train(RecordingAgent(actions=(0, 1, 1, 1)), Corridor(), 2)
    assert frame["collision"].tolist() == [True, True]  # each episode starts with a bump
    assert frame["length"].tolist() == [4, 4]


class StatsAgent(RecordingAgent):
    def __init__(self):
        super().__init__()
        self.episodes = 0

    def end(self, reward, obs, terminated):
        self.episodes += 1

    def episode_stats(self):
        return {"loss": 1.0 / self.episodes, "epsilon": 0.5}


def test_episode_stats_become_columns():
    frame = train(StatsAgent(), Corridor(), 3)
    assert frame["loss"].tolist() == [1.0, 0.5, 1 / 3] and (frame["epsilon"] == 0.5).all()

    class Clash(StatsAgent):
        def episode_stats(self):
            return {"return": 0.0}

    with pytest.raises(ValueError, match="reserved column"):
        train(Clash(), Corridor(), 1)


# ================================================================ evaluate
class Forever(gym.Env):
    observation_space = gym.spaces.Discrete(1)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 0, 0.0, False, False, {}


def test_evaluate_uses_greedy_and_does_not_learn():
    agent = QLearning(48, 4, seed=0)
    env = gym.make("rlnav_edu/CliffWalking-v0")
    train(agent, env, 100, seed=0)
    table = agent.Q.copy()
    frame = evaluate(agent, env, 5, seed=3)
    assert np.array_equal(agent.Q, table)
    assert frame["return"].tolist() == [-13.0] * 5 and frame["success"].all()
    recorder = RecordingAgent()
    evaluate(recorder, Corridor(), 2)
    assert {call[0] for call in recorder.calls} == {"greedy"}


def test_evaluate_caps_episodes_without_a_time_limit():
    assert time_limit(Forever()) is None
    assert evaluate(RecordingAgent(), Forever(), 2)["length"].tolist() == [1000, 1000]
    limited = gym.wrappers.TimeLimit(Forever(), max_episode_steps=7)
    assert time_limit(limited) == 7
    assert evaluate(RecordingAgent(), limited, 1)["length"].tolist() == [7]
    assert time_limit(gym.make("rlnav_edu/CliffWalking-v0")) == 1000


def test_greedy_rollout_records_the_path():
    agent = QLearning(48, 4, seed=0)
    env = gym.make("rlnav_edu/CliffWalking-v0")
    train(agent, env, 200, seed=0)
    rollout = greedy_rollout(agent, env, seed=0)
    assert rollout["observations"][0] == 36 and rollout["observations"][-1] == 47
    assert len(rollout["observations"]) == len(rollout["actions"]) + 1 == 14
    assert rollout["terminated"] and not rollout["truncated"] and rollout["success"]


# ================================================================ compare
def factories():
    return {"sarsa": agent_factory("sarsa"), "q-learning": agent_factory("q-learning", epsilon=0.2)}


def test_compare_frame_and_summary():
    frame, summary = compare(factories(), "rlnav_edu/CliffWalking-v0", 3, 20)
    assert list(frame.columns[:2]) == ["algo", "world"]
    assert frame.groupby(["algo", "seed"]).size().tolist() == [20] * 6
    assert frame["algo"].unique().tolist() == ["sarsa", "q-learning"]
    assert (frame["world"] == "rlnav_edu/CliffWalking-v0").all()
    # each run is exactly train() of the same factory and seed
    env = gym.make("rlnav_edu/CliffWalking-v0")
    alone = train(make_agent("q-learning", env, 2, epsilon=0.2), env, 20, seed=2)
    part = frame[(frame["algo"] == "q-learning") & (frame["seed"] == 2)].reset_index(drop=True)
    pd.testing.assert_frame_equal(part.drop(columns=["algo", "world"]), alone)
    # the summary: mean and t interval of the per-seed means
    row = summary.set_index("algo").loc["sarsa"]
    per_seed = frame[frame["algo"] == "sarsa"].groupby("seed")["return"].mean()
    mean, low, high = mean_ci(per_seed.to_numpy())
    assert (row["seeds"], row["episodes"]) == (3, 20)
    interval = (row["return_mean"], row["return_ci_low"], row["return_ci_high"])
    assert interval == pytest.approx((mean, low, high))
    assert row["success_rate"] == pytest.approx(1.0)


def test_compare_seed_lists_and_errors():
    frame, _ = compare({"sarsa": agent_factory("sarsa")}, "rlnav_edu/CliffWalking-v0", [4, 9], 3)
    assert sorted(frame["seed"].unique()) == [4, 9]
    for bad in (0, [], [1, 1]):
        with pytest.raises(ValueError, match="seeds"):
            compare({"sarsa": agent_factory("sarsa")}, "rlnav_edu/CliffWalking-v0", bad, 3)
    with pytest.raises(ValueError, match="no agents"):
        compare({}, "rlnav_edu/CliffWalking-v0", 2, 3)


def test_summary_without_success_reports():
    frame, summary = compare({"q": agent_factory("q-learning")}, "CliffWalking-v1", 2, 5)
    assert frame["success"].isna().all() and np.isnan(summary["success_rate"].iloc[0])
    assert summarize(frame).equals(summary)


def test_identical_results_whichever_executor():
    reference, reference_summary = compare(factories(), "rlnav_edu/CliffWalking-v0", 3, 15)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        threaded, _ = compare(factories(), "rlnav_edu/CliffWalking-v0", 3, 15, executor=pool)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        processes, process_summary = compare(factories(), "rlnav_edu/CliffWalking-v0", 3, 15, executor=pool)
    pd.testing.assert_frame_equal(threaded, reference)
    pd.testing.assert_frame_equal(processes, reference)
    pd.testing.assert_frame_equal(process_summary, reference_summary)


def _interrupting_factory(env, seed):
    if seed == 2:
        raise KeyboardInterrupt
    return make_agent("sarsa", env, seed)


def test_interrupt_keeps_finished_runs():
    with pytest.raises(ComparisonInterrupted) as info:
        compare({"sarsa": _interrupting_factory}, "rlnav_edu/CliffWalking-v0", 4, 5)
    assert (info.value.finished, info.value.total) == (2, 4)
    assert sorted(info.value.frame["seed"].unique()) == [0, 1]


def _failing_factory(env, seed):
    raise ValueError(f"no agent for seed {seed}")


def test_a_failing_run_propagates_from_any_executor():
    with pytest.raises(ValueError, match="no agent for seed 0"):
        compare({"bad": _failing_factory}, "rlnav_edu/CliffWalking-v0", 2, 3)
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool, \
            pytest.raises(ValueError, match="no agent for seed"):
        compare({"bad": _failing_factory}, "rlnav_edu/CliffWalking-v0", 3, 3, executor=pool)


@pytest.mark.slow
def test_compare_on_a_dask_local_cluster():
    distributed = pytest.importorskip("distributed")
    reference, _ = compare(factories(), "rlnav_edu/CliffWalking-v0", 2, 10)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        executor = client.get_executor()
        frame, _ = compare(factories(), "rlnav_edu/CliffWalking-v0", 2, 10, executor=executor,
                           env_kwargs={})
    pd.testing.assert_frame_equal(frame, reference)


def test_factories_pickle():
    import pickle

    factory = pickle.loads(pickle.dumps(functools.partial(make_agent, "sarsa", alpha=0.2)))
    agent = factory(gym.make("rlnav_edu/CliffWalking-v0"), 3)
    assert agent.alpha == 0.2 and agent.seed == 3


# ================================================================ plots of the frames
def test_moving_average_by_hand():
    from rlnav_edu.plotting import moving_average

    assert np.allclose(moving_average([1, 2, 3, 4, 5], 2), [1, 1.5, 2.5, 3.5, 4.5])
    assert np.allclose(moving_average([4.0, 0.0, 2.0], 5), [4.0, 2.0, 2.0])
    assert np.array_equal(moving_average([3.0, 1.0], 1), [3.0, 1.0])
    with pytest.raises(ValueError, match="window"):
        moving_average([1.0], 0)


def test_learning_curves_mean_and_t_band_across_seeds():
    from matplotlib.collections import PolyCollection

    from rlnav_edu.plotting import moving_average, plot_learning_curves, plot_summary
    from rlnav_edu.stats import student_t_ppf

    frame, summary = compare(factories(), "rlnav_edu/CliffWalking-v0", 3, 12)
    ax = plot_learning_curves(frame, window=4)
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"sarsa", "q-learning"}
    table = frame[frame["algo"] == "sarsa"].pivot(index="episode", columns="seed", values="return")
    smoothed = np.column_stack([moving_average(table[c].to_numpy(), 4) for c in table.columns])
    assert np.allclose(lines["sarsa"].get_ydata(), smoothed.mean(axis=1))
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 2
    half = student_t_ppf(0.975, 2) * smoothed.std(axis=1, ddof=1) / np.sqrt(3)
    top = bands[0].get_paths()[0].vertices[:, 1]
    assert np.isclose(top.max(), (smoothed.mean(axis=1) + half).max())
    single = plot_learning_curves(train(QLearning(48, 4, seed=0), gym.make("rlnav_edu/CliffWalking-v0"), 5),
                                  label="q", window=2)
    assert not [c for c in single.collections if isinstance(c, PolyCollection)]  # one seed: no band
    assert len(plot_summary(summary).patches) == 2
    with pytest.raises(ValueError, match="no column 'loss'"):
        plot_learning_curves(frame, y="loss")
