"""Draw docs/figures/vector_throughput.png: Greenhouse-v0 environment steps per second against the
number of worlds stepped together, for NavVectorEnv, gymnasium's SyncVectorEnv and a lone world.

Every curve drives the benchmark's local-goal follower (tests/benchmarks/test_bench_greenhouse.py)
to a fixed goal, ``STEPS`` environment steps per run, the fastest of ``REPEATS`` interleaved rounds,
one core; a lone ``Nav-v0`` (24 beams, the benchmark's random commands) runs in the same rounds.
Run from the repository root on an idle machine: ``python docs/figures/make_vector_figure.py``
(about three minutes); it prints the table that docs/vector.md quotes.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from threadpoolctl import threadpool_limits

import rlnav_edu  # noqa: F401  (registers the environments)

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from tests.benchmarks.rollout import replay  # noqa: E402
from tests.benchmarks.test_bench_greenhouse import follow_local_goal, follow_local_goal_vector  # noqa: E402

OUT = Path(__file__).with_name("vector_throughput.png")
GOAL = (0.75, 3.0)
STEPS = 4096
REPEATS = 5
WORLDS = (1, 2, 4, 8, 16, 32, 64, 128)


def _timed(run) -> float:
    start = time.perf_counter()
    run(STEPS)
    return time.perf_counter() - start


def main(out: Path = OUT) -> None:
    lone = gym.make("rlnav_edu/Greenhouse-v0", goal=GOAL)
    nav = gym.make("rlnav_edu/Nav-v0")
    nav_actions = np.random.default_rng(0).integers(0, 5, STEPS).tolist()
    runs = {"lone": lambda n: follow_local_goal(lone, n), "nav": lambda n: replay(nav, nav_actions[:n])}
    for k in WORLDS:
        for label, mode in (("NavVectorEnv", "vector_entry_point"), ("SyncVectorEnv", "sync")):
            env = gym.make_vec("rlnav_edu/Greenhouse-v0", num_envs=k, vectorization_mode=mode, goal=GOAL)
            runs[label, k] = lambda n, env=env: follow_local_goal_vector(env, n)
    for run in runs.values():
        run(STEPS // 4)                                      # warm the caches
    # Rounds over every setting, lone world included: the host's speed drifts (by 1.6x within an
    # hour here), and interleaving lets the fastest round of each setting see the same machine.
    fastest = dict.fromkeys(runs, math.inf)
    for _ in range(REPEATS):
        for key, run in runs.items():
            fastest[key] = min(fastest[key], _timed(run))
    lone_rate = STEPS / fastest["lone"]
    rates = {label: [STEPS / fastest[label, k] for k in WORLDS]
             for label in ("NavVectorEnv", "SyncVectorEnv")}
    nav_rate = STEPS / fastest["nav"]
    print(f"lone Greenhouse-v0: {lone_rate:,.0f} steps/s; lone Nav-v0 (24 beams): {nav_rate:,.0f} steps/s")
    print("worlds | NavVectorEnv | SyncVectorEnv | NavVectorEnv / lone")
    for i, k in enumerate(WORLDS):
        print(f"{k:6d} | {rates['NavVectorEnv'][i]:12,.0f} | {rates['SyncVectorEnv'][i]:13,.0f} | "
              f"{rates['NavVectorEnv'][i] / lone_rate:.2f}x")

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(WORLDS, rates["NavVectorEnv"], "o-", label="NavVectorEnv (one batched cast per step)")
    ax.plot(WORLDS, rates["SyncVectorEnv"], "s--", label="gymnasium SyncVectorEnv")
    ax.axhline(lone_rate, color="grey", lw=1, label=f"one Greenhouse-v0 ({lone_rate:,.0f} steps/s)")
    ax.axhline(nav_rate, color="tab:green", lw=1, ls="-.",
               label=f"one Nav-v0, 24 beams ({nav_rate:,.0f} steps/s)")
    ax.axhline(10_000, color="tab:red", lw=1, ls=":", label="issue 11's target, 10,000 steps/s")
    ax.set_xscale("log", base=2)
    ax.set_xticks(WORLDS, [str(k) for k in WORLDS])
    ax.set_xlabel("worlds stepped together (num_envs)")
    ax.set_ylabel("environment steps per second (one core)")
    ax.set_title("Greenhouse-v0, 104 beams, local-goal follower")
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
