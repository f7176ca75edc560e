"""The loop every environment-step benchmark times, so each world is measured alike."""

from __future__ import annotations

import gymnasium as gym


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
