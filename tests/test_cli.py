"""The rlnav-edu command, end to end in temporary folders, error exits included."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from rlnav_edu.agents import Sarsa, load_agent
from rlnav_edu.cli import main


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def files(folder: Path) -> set[str]:
    return {str(path.relative_to(folder)) for path in folder.rglob("*")}


# ================================================================ maps
def test_maps_lists_the_bundled_maps(workdir, capsys):
    assert main(["maps"]) == 0
    out = capsys.readouterr().out
    for name in ("cliff", "windy", "four-rooms", "frozen-4x4"):
        assert name in out
    assert files(workdir) == set()


def test_maps_prints_and_draws(workdir, capsys):
    assert main(["maps", "cliff", "windy", "--out", "figs"]) == 0
    out = capsys.readouterr().out
    assert "SCCCCCCCCCCG" in out and "# windy" in out
    assert {"figs/cliff.png", "figs/windy.png"} <= files(workdir)
    assert (workdir / "figs/cliff.png").read_bytes()[:4] == b"\x89PNG"


# ================================================================ train and eval
def test_train_writes_its_three_files_in_the_default_folder(workdir, capsys):
    assert main(["train", "--world", "cliff", "--algo", "sarsa", "--episodes", "40"]) == 0
    out = capsys.readouterr().out
    folder = workdir / "runs" / "cliff-sarsa-0"
    assert files(folder) == {"episodes.csv", "agent.npz", "learning_curve.png"}
    frame = pd.read_csv(folder / "episodes.csv")
    assert list(frame.columns) == ["episode", "return", "length", "success", "collision", "seed"]
    assert len(frame) == 40 and (frame["seed"] == 0).all()
    agent = load_agent(folder / "agent.npz")
    assert isinstance(agent, Sarsa) and agent.episodes == 40
    assert "trained sarsa on rlnav_edu/CliffWalking-v0 for 40 episodes" in out


def test_train_options_seed_out_and_gymnasium_ids(workdir):
    assert main(["train", "--world", "FrozenLake-v1", "--algo", "q-learning", "--episodes", "30",
                 "--seed", "3", "--gamma", "0.99", "--alpha", "0.1"]) == 0
    agent = load_agent(workdir / "runs" / "FrozenLake-v1-q-learning-3" / "agent.npz")
    assert (agent.gamma, agent.alpha, agent.n_states) == (0.99, 0.1, 16)
    assert main(["train", "--world", "rlnav_edu/WindyGridworld-v0", "--algo", "double-q",
                 "--episodes", "5", "--out", "mine"]) == 0
    assert files(workdir / "mine") == {"episodes.csv", "agent.npz", "learning_curve.png"}


def test_eval_writes_eval_csv_and_prints_counts(workdir, capsys):
    assert main(["train", "--world", "cliff", "--algo", "q-learning", "--episodes", "200"]) == 0
    capsys.readouterr()
    agent_file = "runs/cliff-q-learning-0/agent.npz"
    assert main(["eval", "--world", "cliff", "--agent", agent_file, "--episodes", "20"]) == 0
    out = capsys.readouterr().out
    assert "success 20/20, collisions in 0/20 episodes" in out
    frame = pd.read_csv(workdir / "runs/cliff-q-learning-0/eval.csv")
    assert len(frame) == 20 and (frame["return"] == -13).all()
    assert main(["eval", "--world", "cliff", "--agent", agent_file, "--episodes", "3", "--out", "ev"]) == 0
    assert files(workdir / "ev") == {"eval.csv"}


def test_eval_on_a_world_without_success_reports(workdir, capsys):
    assert main(["train", "--world", "CliffWalking-v1", "--algo", "sarsa", "--episodes", "20"]) == 0
    capsys.readouterr()
    assert main(["eval", "--world", "CliffWalking-v1", "--agent",
                 "runs/CliffWalking-v1-sarsa-0/agent.npz", "--episodes", "2"]) == 0
    assert "success not reported by this world" in capsys.readouterr().out


# ================================================================ compare and demo
def test_compare_writes_results_summary_and_figure(workdir, capsys):
    argv = ["compare", "--world", "cliff", "--algos", "sarsa,q-learning", "--seeds", "2", "--episodes", "20"]
    assert main([*argv, "--out", "one"]) == 0
    out = capsys.readouterr().out
    assert files(workdir / "one") == {"results.csv", "summary.csv", "comparison.png"}
    results = pd.read_csv(workdir / "one/results.csv")
    assert results.groupby(["algo", "seed"]).size().tolist() == [20] * 4
    summary = pd.read_csv(workdir / "one/summary.csv")
    assert summary["algo"].tolist() == ["sarsa", "q-learning"]
    assert "return (95% CI)" in out
    assert main([*argv, "--out", "two", "--workers", "2"]) == 0
    assert (workdir / "two/results.csv").read_bytes() == (workdir / "one/results.csv").read_bytes()
    assert main(["compare", "--world", "cliff", "--algos", "expected-sarsa", "--seeds", "1",
                 "--episodes", "3"]) == 0
    assert "runs/cliff-expected-sarsa" in files(workdir)


def test_demo_small(workdir, capsys):
    assert main(["demo", "--seeds", "2", "--episodes", "60", "--out", "d"]) == 0
    out = capsys.readouterr().out
    assert "sarsa" in out and "q-learning" in out and "greedy path" in out
    assert files(workdir / "d") == {"results.csv", "summary.csv", "comparison.png", "paths.png"}


@pytest.mark.slow
def test_demo_as_installed_with_no_arguments(tmp_path):
    command = [shutil.which("rlnav-edu")] if shutil.which("rlnav-edu") else [sys.executable, "-m",
                                                                                 "rlnav_edu"]
    started = time.perf_counter()
    result = subprocess.run([*command, "demo"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    elapsed = time.perf_counter() - started
    assert result.returncode == 0, result.stderr
    assert "SARSA vs Q-learning on the cliff" in result.stdout
    assert files(tmp_path / "runs/demo") == {"results.csv", "summary.csv", "comparison.png", "paths.png"}
    summary = pd.read_csv(tmp_path / "runs/demo/summary.csv").set_index("algo")
    assert summary.loc["sarsa", "return_ci_low"] > summary.loc["q-learning", "return_ci_high"]
    print(f"rlnav-edu demo took {elapsed:.1f} s")


def test_python_dash_m_help():
    result = subprocess.run([sys.executable, "-m", "rlnav_edu", "--help"], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0
    for command in ("maps", "train", "eval", "compare", "demo"):
        assert command in result.stdout


def test_maps_into_a_closed_pipe_ends_quietly():
    """``rlnav-edu maps | head``: the reader has gone before anything is written."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([sys.executable, "-m", "rlnav_edu", "maps"], stdout=write_end,
                              stderr=subprocess.PIPE, timeout=120)
    finally:
        os.close(write_end)
    assert proc.stderr == b""
    assert proc.returncode == 141  # what a program killed by SIGPIPE reports


def test_maps_piped_into_head_prints_its_first_line_and_no_traceback():
    proc = subprocess.run(f"'{sys.executable}' -m rlnav_edu maps | head -n 1", shell=True,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.split() == ["name", "rows", "x", "cols", "cell", "[m]", "description"]


# ================================================================ errors
@pytest.fixture
def saved_agent(tmp_path_factory):
    folder = tmp_path_factory.mktemp("agent")
    return str(Sarsa(48, 4, seed=0).save(folder / "agent.npz"))


ERRORS = [
    (["train", "--world", "atlantis", "--algo", "sarsa"], "unknown world 'atlantis'"),
    (["train", "--world", "cliff", "--algo", "alphazero"], "unknown algorithm 'alphazero'"),
    (["train", "--world", "cliff", "--algo", "sarsa", "--alpha", "2"], "alpha must be in (0, 1], got 2.0"),
    (["train", "--world", "rlnav_edu/Grid-v0", "--algo", "sarsa"], "GridWorld needs map="),
    (["train", "--world", "CartPole-v1", "--algo", "q-learning"], "needs Discrete observations"),
    (["compare", "--world", "cliff", "--algos", "sarsa,nope"], "unknown algorithm 'nope'"),
    (["compare", "--world", "MountainCar-v0", "--algos", "sarsa"], "world 'MountainCar-v0' has observation"),
    (["compare", "--world", "cliff", "--algos", "sarsa,sarsa"], "lists an algorithm twice"),
    (["compare", "--world", "cliff", "--algos", ","], "names no algorithm"),
    (["compare", "--world", "nowhere", "--algos", "sarsa"], "unknown world 'nowhere'"),
    (["eval", "--world", "cliff", "--agent", "missing.npz"], "'missing.npz' does not exist"),
    (["eval", "--world", "windy", "--agent", "{agent}"], "48 x 4 table, world 'rlnav_edu/WindyGridworld-v0'"),
    (["eval", "--world", "cliff", "--agent", "corrupt.npz"], "not a readable agent file"),
    (["maps", "atlantis"], "no bundled map named 'atlantis'"),
    (["maps", "--out", "figs"], "--out needs map names"),
    (["train", "--world", "cliff", "--algo", "sarsa", "--out", "taken"], "is an existing file"),
]


@pytest.mark.parametrize("argv, message", ERRORS, ids=[" ".join(a[:3]) + f" {i}" for i, (a, _) in
                                                         enumerate(ERRORS)])
def test_errors_exit_2_with_one_line_and_write_nothing(workdir, capsys, saved_agent, argv, message):
    (workdir / "corrupt.npz").write_bytes(b"PK\x03\x04 definitely not an archive")
    (workdir / "taken").write_text("a file, not a folder")
    before = files(workdir)
    argv = [arg.replace("{agent}", saved_agent) for arg in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert message in lines[0] and lines[0].startswith(f"rlnav-edu {argv[0]}: error: ")
    assert "Traceback" not in captured.err
    assert files(workdir) == before


def test_unknown_world_error_lists_every_registered_rlnav_edu_world(workdir, capsys):
    import gymnasium as gym

    assert main(["train", "--world", "atlantis", "--algo", "sarsa"]) == 2
    error = capsys.readouterr().err
    ours = [env_id for env_id in gym.registry if env_id.startswith("rlnav_edu/")]
    assert len(ours) >= 10
    missing = [env_id for env_id in ours if env_id not in error]
    assert not missing, error
    for name in ("cliff", "windy", "nav-quantized"):  # and the short world names
        assert name in error


@pytest.mark.parametrize("argv", [
    ["train", "--world", "cliff"],                                          # --algo is required
    ["train", "--algo", "sarsa"],                                           # --world is required
    ["train", "--world", "cliff", "--algo", "sarsa", "--episodes", "-5"],
    ["train", "--world", "cliff", "--algo", "sarsa", "--episodes", "many"],
    ["compare", "--world", "cliff", "--algos", "sarsa", "--seeds", "0"],
    ["eval", "--world", "cliff"],
    ["fly"],
    [],
])
def test_bad_flags_exit_2_with_argparse_message(workdir, capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "usage: rlnav-edu" in capsys.readouterr().err
    assert files(workdir) == set()
