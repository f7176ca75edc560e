"""Exact planning: value iteration, policy iteration, greedy policies, A* and distance fields.

These are the ground truth every learning algorithm in rlnav_edu is tested
against, in three modules:

* :mod:`rlnav_edu.planning.dynamic_programming` — the Bellman backups on a model in
  gymnasium's toy_text layout ``P[s][a] = [(prob, next_state, reward, terminated), ...]``
  (:class:`~rlnav_edu.worlds.grid.GridWorld`, ``FrozenLake-v1``, ``CliffWalking-v1``, ...);
* :mod:`rlnav_edu.planning.paths` — A* and path smoothing on an occupancy grid;
* :mod:`rlnav_edu.planning.fields` — distance fields (the shortest-path distance from every
  cell to a goal, with their readable twin) and the walk down them.

Every name is exported here (``from rlnav_edu.planning import value_iteration, astar``).
"""

from rlnav_edu.planning.dynamic_programming import (
    MAX_DENSE_STATES,
    bellman_backup,
    greedy_policy,
    policy_evaluation,
    policy_iteration,
    tabular_model,
    value_iteration,
)
from rlnav_edu.planning.fields import (
    blocked_cells,
    descent_steps,
    distance_counts,
    distance_field,
    distance_field_reference,
    field_from_counts,
    field_path,
    free_moves,
)
from rlnav_edu.planning.paths import astar, segment_free, smooth_path

__all__ = [
    "MAX_DENSE_STATES",
    "astar",
    "bellman_backup",
    "blocked_cells",
    "descent_steps",
    "distance_counts",
    "distance_field",
    "distance_field_reference",
    "field_from_counts",
    "field_path",
    "free_moves",
    "greedy_policy",
    "policy_evaluation",
    "policy_iteration",
    "segment_free",
    "smooth_path",
    "tabular_model",
    "value_iteration",
]
