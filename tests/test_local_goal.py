"""The local-goal tables: each goal's field kept packed, and local goals walked one cell at a time."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import rlnav_edu  # noqa: F401  (registers the environments)
from rlnav_edu.planning import blocked_cells, distance_field
from rlnav_edu.worlds import local_goal
from rlnav_edu.worlds.local_goal import clearance_table, goal_tables, local_goal_table


def world(env_id: str):
    return gym.make(env_id).unwrapped


def free_goal_cells(env, n: int, seed: int) -> list[tuple[int, int]]:
    cells = np.flatnonzero(~blocked_cells(env.map, env.plan_radius).reshape(-1))
    chosen = np.random.default_rng(seed).choice(cells, n, replace=False)
    return [divmod(int(c), env.map.n_cols) for c in chosen]


@pytest.mark.parametrize("env_id", ["rlnav_edu/Greenhouse-v0", "rlnav_edu/HospitalLobby-v0"])
def test_the_local_goal_of_every_cell_is_the_tables(env_id):
    """Walking one cell at a time (GoalTables.local_goal) gives local_goal_table's cell, on every cell."""
    env = world(env_id)
    fixed = [] if env.goal is None else [env.map.world_to_cell(*env.goal)]  # the hospital's B
    for goal in fixed + free_goal_cells(env, 3, seed=1):
        tables = goal_tables(env.map, goal, env.plan_radius, env.look_ahead)
        table, _ = local_goal_table(tables.field, env.map.resolution, env.look_ahead,
                                    prefer=clearance_table(env.map))
        walked = [tables.local_goal(cell) for cell in range(tables.field.size)]
        np.testing.assert_array_equal(walked, table)
        np.testing.assert_array_equal(tables.targets, table)
        assert not tables.targets.flags.writeable


def test_a_goal_that_comes_back_gets_the_same_field_from_the_packed_store(monkeypatch):
    env = world("rlnav_edu/Greenhouse-v0")
    monkeypatch.setattr(local_goal, "GOAL_TABLES_PER_MAP", 1)  # every second goal misses the recent tables
    first, second = free_goal_cells(env, 2, seed=2)
    field = goal_tables(env.map, first, env.plan_radius, env.look_ahead).field
    goal_tables(env.map, second, env.plan_radius, env.look_ahead)
    again = goal_tables(env.map, first, env.plan_radius, env.look_ahead)
    np.testing.assert_array_equal(again.field, field)
    np.testing.assert_array_equal(again.field, distance_field(env.map, first, 8, inflate=env.plan_radius))
    store = env.map.cached(("goal_fields", float(env.plan_radius)), None)
    packed, _ = store.packed[first]
    assert packed.dtype == np.uint16 and packed.size == store.cells.size  # two bytes per free cell


def test_the_packed_store_stays_within_its_budget(monkeypatch):
    env = world("rlnav_edu/Greenhouse-v0")
    store = local_goal._FieldStore(env.map, env.plan_radius)
    one_field = store.cells.size * 2
    monkeypatch.setattr(local_goal, "FIELD_STORE_BYTES", 3 * one_field)
    goals = free_goal_cells(env, 5, seed=3)
    for goal in goals:
        store.field(goal)
    assert list(store.packed) == goals[-3:] and store.nbytes == 3 * one_field
    expected = distance_field(env.map, goals[0], 8, inflate=env.plan_radius)
    np.testing.assert_array_equal(store.field(goals[0]), expected)


def test_counts_too_large_for_two_bytes_are_kept_in_four():
    env = world("rlnav_edu/Greenhouse-v0")
    store = local_goal._FieldStore(env.map, env.plan_radius)
    cells = store.cells[:3]
    store._keep((0, 0), cells, np.array([70_000, 1, 0]), np.array([0, 2, 0]))
    packed, base = store.packed[(0, 0)]
    assert packed.dtype == np.uint32 and base == 3
    field = store._unpack(packed, base)
    h = env.map.resolution
    assert field.reshape(-1)[cells].tolist() == [70_000 * h, 1 * h + 2 * (np.sqrt(2) * h), 0.0]
    assert np.isinf(field.reshape(-1)[store.cells[3:]]).all()  # the rest unreachable


def test_goal_tables_pickle_and_keep_walking():
    env = world("rlnav_edu/Greenhouse-v0")
    goal = free_goal_cells(env, 1, seed=4)[0]
    tables = goal_tables(env.map, goal, env.plan_radius, env.look_ahead)
    copy = pickle.loads(pickle.dumps(tables))
    cells = np.flatnonzero(np.isfinite(tables.field.reshape(-1)))[::97].tolist()
    assert [copy.local_goal(c) for c in cells] == [tables.local_goal(c) for c in cells]
    assert copy.field_at[cells[0]] == tables.field_at[cells[0]]


def test_forgetting_the_goal_tables_frees_them_and_plans_again():
    from rlnav_edu.maps import load_map

    grid = load_map("greenhouse")  # a map of its own: no other test's tables on it
    env = world("rlnav_edu/Greenhouse-v0")
    goal = free_goal_cells(env, 1, seed=6)[0]
    field = goal_tables(grid, goal, env.plan_radius, env.look_ahead).field
    goal_tables(grid, goal, env.plan_radius, 0.3)
    assert local_goal.forget_goal_tables(grid) == 3  # two look-aheads' tables, one packed field
    store = grid.cached(("goal_fields", float(env.plan_radius)), None)
    assert not store.packed and store.nbytes == 0
    assert local_goal.forget_goal_tables(grid) == 0
    np.testing.assert_array_equal(goal_tables(grid, goal, env.plan_radius, env.look_ahead).field, field)
