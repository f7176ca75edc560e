"""Greenhouse-v0 (seed S1's world, 104 beams) steps per second, beside Nav-v0 (24 beams) in the same run.

Both go through ``gymnasium.make``. Random actions end a greenhouse episode in a
few steps (its aisles leave 0.23 m each side), so its step benchmark drives the
world the way a trained policy does: a scripted follower of the local goal (turn
on the spot while the local goal is more than 0.3 π off, arc while it is more than
0.05 π off, else drive forward), from random starts to a fixed goal (so a reset
reuses the goal's distance field and the steps are what is timed). A reset with a
new goal (one distance field and local-goal table) is timed on its own. The same follower
drives ``VECTOR_ENVS`` greenhouses at once through ``gymnasium.make_vec(...,
vectorization_mode="vector_entry_point")`` (:class:`~rlnav_edu.worlds.vector.NavVectorEnv`:
one batched LiDAR cast per step), ``N_STEPS`` environment steps in all. Measure with
``python -m pytest tests/benchmarks/test_bench_greenhouse.py --benchmark-enable -s``;
steps/s = ``N_STEPS / mean`` for each (environment steps for the vector env). With benchmarks
enabled the vector test also times the ``VECTOR_ENVS`` greenhouses and ``Nav-v0``'s random steps in
alternating rounds (``INTERLEAVED_ROUNDS`` each, so a drift of the host's speed hits both alike),
prints both medians in steps/s and their ratio, and stores them in ``extra_info``. The
``greenhouse-random-rollout`` group times random actions through ``gymnasium.make`` (an episode
ends every ~9 steps, each reset draws a new goal): with the goals' fields already kept, with every
field planned afresh, and with a fixed goal (resets that need no new field: the step loop's
ceiling). ``greenhouse-distance-field`` times ten distance fields, fast and readable.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.planning import distance_field, distance_field_reference
from rlnav_edu.worlds.local_goal import forget_goal_tables
from tests.benchmarks.rollout import interleaved_ratio, replay

N_STEPS = 5_000
VECTOR_ENVS = 64
INTERLEAVED_ROUNDS = 7


def follow_local_goal(env: gym.Env, n_steps: int) -> int:
    """Step the scripted local-goal follower ``n_steps`` times; return the episodes finished."""
    obs, _ = env.reset(seed=0)
    step, reset = env.step, env.reset
    episodes = 0
    for _ in range(n_steps):
        bearing = obs[2]
        if abs(bearing) < 0.05:
            action = 0
        elif abs(bearing) < 0.3:
            action = 1 if bearing > 0 else 2
        else:
            action = 3 if bearing > 0 else 4
        obs, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            episodes += 1
            obs, _ = reset()
    return episodes


def follower_actions(bearing: np.ndarray) -> np.ndarray:
    """:func:`follow_local_goal`'s rule for a batch of local-goal bearings ``obs[:, 2]``."""
    turn = np.where(bearing > 0, 3, 4)
    arc = np.where(bearing > 0, 1, 2)
    return np.where(np.abs(bearing) < 0.05, 0, np.where(np.abs(bearing) < 0.3, arc, turn))


def follow_local_goal_vector(env, n_steps: int) -> int:
    """The follower in ``env.num_envs`` worlds at once for ``n_steps`` environment steps in all;
    return the episodes finished."""
    obs, _ = env.reset(seed=0)
    episodes = 0
    for _ in range(n_steps // env.num_envs):
        obs, _, terminated, truncated, _ = env.step(follower_actions(obs[:, 2]))
        episodes += int(np.count_nonzero(terminated | truncated))
    return episodes


@pytest.mark.benchmark(group="greenhouse-step")
def test_bench_nav_v0_random_actions(benchmark):
    env = gym.make("rlnav_edu/Nav-v0")
    actions = np.random.default_rng(0).integers(0, 5, N_STEPS).tolist()
    assert benchmark(replay, env, actions) > 0


@pytest.mark.benchmark(group="greenhouse-step")
def test_bench_greenhouse_v0_local_goal_follower(benchmark):
    env = gym.make("rlnav_edu/Greenhouse-v0", goal=(0.75, 3.0))
    assert env.unwrapped.lidar.n_beams == 104
    assert benchmark(follow_local_goal, env, N_STEPS) > 0


@pytest.mark.benchmark(group="greenhouse-step")
def test_bench_greenhouse_v0_vector_local_goal_follower(benchmark):
    env = gym.make_vec("rlnav_edu/Greenhouse-v0", num_envs=VECTOR_ENVS,
                       vectorization_mode="vector_entry_point", goal=(0.75, 3.0))
    assert benchmark(follow_local_goal_vector, env, N_STEPS) > 0
    if benchmark.disabled:
        return
    nav, actions = gym.make("rlnav_edu/Nav-v0"), np.random.default_rng(0).integers(0, 5, N_STEPS).tolist()
    ratio, ours_s, nav_s = interleaved_ratio(lambda: follow_local_goal_vector(env, N_STEPS),
                                             lambda: replay(nav, actions), calls=1, blocks=INTERLEAVED_ROUNDS)
    rates = {"steps_per_s": N_STEPS / ours_s, "nav_v0_steps_per_s": N_STEPS / nav_s}
    benchmark.extra_info.update(rates, interleaved_ratio=ratio)
    print(f"\n[{VECTOR_ENVS} vector greenhouses, 104 beams, vs one Nav-v0, 24 beams; medians of "
          f"{INTERLEAVED_ROUNDS} alternating rounds] {rates['steps_per_s']:,.0f} against "
          f"{rates['nav_v0_steps_per_s']:,.0f} environment steps/s: {ratio:.2f}x")


def test_vector_follower_is_the_single_follower():
    """The batched rule picks the single follower's action for every bearing."""
    bearings = np.linspace(-1, 1, 401, dtype=np.float32)
    expected = []
    for bearing in bearings:
        if abs(bearing) < 0.05:
            expected.append(0)
        elif abs(bearing) < 0.3:
            expected.append(1 if bearing > 0 else 2)
        else:
            expected.append(3 if bearing > 0 else 4)
    np.testing.assert_array_equal(follower_actions(bearings), expected)


@pytest.mark.benchmark(group="greenhouse-reset")
def test_bench_greenhouse_v0_reset(benchmark):
    env = gym.make("rlnav_edu/Greenhouse-v0")
    env.reset(seed=0)
    obs, _ = benchmark(env.reset)
    assert obs.shape == (107,)


@pytest.mark.benchmark(group="greenhouse-random-rollout")
def test_bench_greenhouse_v0_random_actions(benchmark):
    """Random actions through ``gymnasium.make``: an episode ends every ~9 steps and every reset
    draws a new goal. Every round replays the same episodes, so from the second round on each goal's
    field comes from the map's packed store (:func:`~rlnav_edu.worlds.local_goal.goal_tables`): the
    rollout of a long run, once the goals have been seen. steps/s = ``N_STEPS / mean``."""
    env = gym.make("rlnav_edu/Greenhouse-v0")
    actions = np.random.default_rng(0).integers(0, 5, N_STEPS).tolist()
    assert benchmark(replay, env, actions) > N_STEPS // 50


@pytest.mark.benchmark(group="greenhouse-random-rollout")
def test_bench_greenhouse_v0_random_actions_first_visits(benchmark):
    """The same rollout with the map's goal tables forgotten before every round
    (:func:`~rlnav_edu.worlds.local_goal.forget_goal_tables`), so every new goal plans its distance
    field (scipy's Dijkstra): the first episodes of a fresh process."""
    env = gym.make("rlnav_edu/Greenhouse-v0")
    actions = np.random.default_rng(0).integers(0, 5, N_STEPS).tolist()

    def forget() -> None:
        forget_goal_tables(env.unwrapped.map)

    assert benchmark.pedantic(replay, (env, actions), setup=forget, rounds=5, iterations=1) > N_STEPS // 50


@pytest.mark.benchmark(group="greenhouse-distance-field")
def test_bench_distance_field(benchmark):
    """One greenhouse distance field (5,224 free cells): scipy's Dijkstra with the counts decoded."""
    env = gym.make("rlnav_edu/Greenhouse-v0").unwrapped
    goals = held_out_goals(env)
    benchmark(lambda: [distance_field(env.map, goal, 8, inflate=env.plan_radius) for goal in goals])


@pytest.mark.benchmark(group="greenhouse-distance-field")
def test_bench_distance_field_reference(benchmark):
    """The same fields by the readable twin (a heap Dijkstra in Python): the baseline of the one above."""
    env = gym.make("rlnav_edu/Greenhouse-v0").unwrapped
    goals = held_out_goals(env)
    benchmark(lambda: [distance_field_reference(env.map, goal, 8, inflate=env.plan_radius) for goal in goals])


def held_out_goals(env, n: int = 10) -> list[tuple[int, int]]:
    """The goal cells of the first ``n`` held-out pairs."""
    return [env.map.world_to_cell(row[3], row[4]) for row in env.eval_pairs[:n]]


@pytest.mark.benchmark(group="greenhouse-random-rollout")
def test_bench_greenhouse_v0_random_actions_fixed_goal(benchmark):
    """The same random actions with a fixed goal: the resets reuse its tables, so this is the step
    loop with resets that cost a placement and a scan only (the ceiling of the rollout above)."""
    env = gym.make("rlnav_edu/Greenhouse-v0", goal=(0.75, 3.0))
    actions = np.random.default_rng(0).integers(0, 5, N_STEPS).tolist()
    assert benchmark(replay, env, actions) > N_STEPS // 50
