"""What the benchmarks share: the loop every environment-step benchmark times, so each world is
measured alike, and the interleaved timing that compares two callables on the same machine state."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np


def replay(env: gym.Env, actions: list[int]) -> int:
    """Step through ``actions``, resetting when an episode ends; return the episodes finished."""
    env.reset(seed=0)
    step, reset = env.step, env.reset
    episodes = 0
    for action in actions:
        _, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            episodes += 1
            reset()
    return episodes


def interleaved_ratio(ours, theirs, calls=200, blocks=15):
    """Median per-call time of ``theirs`` / ``ours``, timing alternating blocks of ``calls`` calls.

    Returns ``(ratio, ours_s, theirs_s)``. The host's speed drifts (by 1.6x within minutes on this
    shared machine), and alternating the blocks lets both sides see the same drift.
    """
    ours(), theirs()
    times = {"ours": [], "theirs": []}
    for _ in range(blocks):
        for name, fn in (("ours", ours), ("theirs", theirs)):
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            times[name].append((time.perf_counter() - start) / calls)
    ours_s, theirs_s = float(np.median(times["ours"])), float(np.median(times["theirs"]))
    return theirs_s / ours_s, ours_s, theirs_s
