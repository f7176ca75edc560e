"""Seed S0's experiment (rlnav_edu.papers.s0_telepresence): settings, agents, demonstrations, quick run."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from rlnav_edu.papers import SUMMARY_COLUMNS, get_system
from rlnav_edu.papers import s0_telepresence as s0
from rlnav_edu.replay import FrameStackReplay
from rlnav_edu.worlds.hospital import VERIFICATION_STARTS


def test_registered_and_settings_follow_the_contract():
    assert get_system("s0") is s0
    contract = {"astar", "ddqn", "history-ddqn", "gru-ddqn", "ddqn-delay4", "ddqn-augmented-delay4",
                "history-ddqn-delay4", "gru-ddqn-delay4", "teleop-stop", "teleop-hold", "shared"}
    assert contract <= set(s0.SETTINGS)
    assert set(s0.METRICS) == {"success", "collision", "trip_length_m", "trip_time_s", "spl", "train_s"}
    assert s0.PAPER[("astar", "trip_length_m")] == 9.17 and s0.PAPER[("gru-ddqn", "trip_time_s")] == 80.9
    assert s0.DELAY == 4 and s0.HISTORY == 8


def test_learned_settings_decode_to_network_delay_and_input():
    assert s0.learner("ddqn") == ("mlp", 0, False)
    assert s0.learner("ddqn-augmented-delay4") == ("mlp", 4, True)
    assert s0.learner("history-ddqn-delay4") == ("history", 4, False)
    assert s0.learner("gru-ddqn") == ("gru", 0, False)
    with pytest.raises(ValueError, match="'astar' is not a learned setting"):
        s0.learner("astar")


@pytest.mark.parametrize("setting", ["ddqn", "ddqn-augmented-delay4", "history-ddqn", "gru-ddqn-delay4"])
def test_envs_and_agents_fit_each_other(setting):
    env = s0.make_env(setting, s0.QUICK)
    agent = s0.make_agent(setting, 0, env, s0.QUICK)
    obs, _ = env.reset(seed=0)
    network, delay, augment = s0.learner(setting)
    base = 30  # 24 beams, Nav-v0's goal vector (3), the local goal (3)
    width = base + (delay * 8 if augment else 0) + (8 if network != "mlp" else 0)  # + the last command
    assert obs.shape == ((s0.HISTORY, width) if network != "mlp" else (width,))
    assert agent.q_values(obs).shape == (8,)
    assert agent.double and agent.tau == s0.AGENT["tau"]
    if network != "mlp":
        assert isinstance(agent.replay, FrameStackReplay)  # each observation stored once
        np.testing.assert_array_equal(obs[:-1], 0.0)  # zero-padded at the trip's start


def test_demonstrations_fill_the_replay_with_the_operators_trips():
    setting = "gru-ddqn"
    env = s0.make_env(setting, s0.QUICK)
    agent = s0.make_agent(setting, 0, env, s0.QUICK)
    added = s0.demonstrations(agent, env, 2, seed=5)
    assert added == len(agent.demos) > 0 and len(agent.replay) == 0  # kept apart from the agent's own
    assert isinstance(agent.demos, FrameStackReplay)
    batch = agent.demos.sample(8, np.random.default_rng(0))
    assert batch["obs"].shape == (8, s0.HISTORY, 38)  # 30 values and the previous command, one-hot
    # 4-step windows: s_t and s_{t+4} share 4 of their 8 observations (or the trip ended sooner)
    full = batch["discount"] == np.float32(s0.AGENT["gamma"] ** 4)
    np.testing.assert_array_equal(batch["obs"][full][:, 4:], batch["next_obs"][full][:, :4])
    assert agent.steps == 0  # demonstrations are data, not steps of the agent


def test_a_star_drive_scores_its_trips_and_spl():
    env = s0.HospitalLobby()
    frame = s0.evaluate_trips(env, s0.OperatorPolicy(s0.operator_for(env)),
                              s0.with_budget(s0.QUICK, eval_trips=3, trials=1, world={}), record=2)
    assert list(frame["set"]) == ["held-out"] * 3 + ["table4"] * len(VERIFICATION_STARTS)
    assert frame["success"].all() and not frame["collision"].any()
    assert np.all(frame["spl"] > 0.8) and np.all(frame["spl"] <= 1.0)
    np.testing.assert_allclose(frame["trip_time_s"], frame["steps"] * env.dt)
    assert frame["trajectory"].notna().sum() == 2


def test_config_errors_are_explained():
    with pytest.raises(ValueError, match=r"S0Config\.steps must be a positive integer"):
        s0.S0Config(steps=0)
    with pytest.raises(ValueError, match=r"eval_trips and outage_trips must lie in \[1, 50\]"):
        s0.S0Config(eval_trips=51)
    with pytest.raises(ValueError, match="unknown setting 'dueling'"):
        s0.run_one("dueling", 0, s0.QUICK)
    with pytest.raises(ValueError, match="s0: seeds must be a positive count"):
        s0.run(quick=True, seeds=0)


@pytest.mark.slow
def test_quick_reproduction_runs_end_to_end_and_writes_every_file(tmp_path):
    config = s0.QUICK  # what `rlnav-edu reproduce s0 --quick` runs
    report = s0.run(quick=True)
    assert list(report.summary.columns) == SUMMARY_COLUMNS
    settings = set(report.summary["setting"])
    assert set(s0.SETTINGS) <= settings
    assert "gru-ddqn-delay4-minus-ddqn-delay4" in settings
    for setting in s0.LEARNED:
        metrics = set(report.summary.loc[report.summary["setting"] == setting, "metric"])
        assert set(s0.METRICS) <= metrics
    for setting in s0.OUTAGE_SETTINGS:
        metrics = set(report.summary.loc[report.summary["setting"] == setting, "metric"])
        assert {"success", "collision", "trip_time_s"} <= metrics
    rates = report.summary[report.summary["metric"].isin(["success", "collision", "spl"])
                           & ~report.summary["setting"].str.contains("-minus-")]
    assert rates["ours"].between(0, 1).all()
    held = report.results[report.results["set"] == "held-out"]
    assert held.groupby(["setting", "seed"]).size().eq(config.eval_trips).all()
    outcome = held["success"].astype(int) + held["collision"].astype(int) + held["timeout"].astype(int)
    assert outcome.eq(1).all()
    outage = report.results[report.results["set"] == "outage"]
    assert set(outage["setting"]) == set(s0.OUTAGE_SETTINGS)
    written = report.write(tmp_path)
    for name in ("results.csv", "summary.csv", "summary.json", "runs.csv", "curves.csv", "checks.csv",
                 "differences.csv", "meta.csv", "trajectories.csv", "headline.png", "check_curves.png",
                 "trips.png", "trip_times.png"):
        assert name in written and (tmp_path / name).stat().st_size > 0
    runs = pd.read_csv(tmp_path / "runs.csv")
    seeds = {s: sorted(runs.loc[runs["setting"] == s, "seed"]) for s in s0.LEARNED}
    assert all(v == seeds["ddqn"] for v in seeds.values())  # paired seeds
    assert math.isfinite(float(report.tables["meta"].set_index("key").loc["total_wall_s", "value"]))


class FixedQ:
    """An 'agent' whose Q-values prefer front (0), then left-front (4)."""

    def q_values(self, obs):
        return np.array([2.0, 0.0, 0.1, 0.1, 1.0, 0.5, 0.0, 0.0])


def test_the_shielded_policy_takes_the_best_safe_command_and_the_operator_replans():
    from rlnav_edu.control import SafetyShield
    from rlnav_edu.worlds.hospital import HospitalLobby

    lobby = HospitalLobby()
    policy = s0.ShieldedPolicy(FixedQ(), SafetyShield(lobby, **s0.FULL.shield))
    assert policy(None, {"pose": (6.0, 4.9, 0.0)}) == 0          # open floor: the greedy command
    x0, y0 = lobby.map.meta["obstacles"][0]
    facing = (x0 - lobby.radius - 0.05, y0 + 0.6, 0.0)             # 5 cm from an obstacle, facing it
    assert policy(None, {"pose": facing}) not in (0, 4, 5)        # no forward command is safe there
    assert s0.operator_for(lobby).replan_distance == s0.REPLAN_DISTANCE
    assert s0.FULL.shield == {"horizon": 2, "margin": 0.03}
