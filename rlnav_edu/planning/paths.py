"""Paths on an occupancy grid: A* and line-of-sight smoothing.

* :func:`astar` — a shortest path between two cells (Hart, Nilsson & Raphael 1968);
* :func:`segment_free` and :func:`smooth_path` — shortcut a grid path to straight
  segments a disk can drive.

The distance from *every* cell to a goal (Dijkstra) is in :mod:`rlnav_edu.planning.fields`.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence

import numpy as np

from rlnav_edu import collision
from rlnav_edu.maps import OccupancyMap, load_map

__all__ = ["astar", "segment_free", "smooth_path"]

Cell = tuple[int, int]


# ======================================================================== A*
_STRAIGHT = ((-1, 0), (0, 1), (1, 0), (0, -1))
_DIAGONAL = ((-1, 1), (1, 1), (1, -1), (-1, -1))


def _checked_cell(grid: OccupancyMap, cell, label: str) -> Cell:
    try:
        row, col = (int(v) for v in cell)
    except (TypeError, ValueError):
        raise ValueError(f"{label}={cell!r}; expected a (row, col) pair of integers") from None
    if not grid.in_bounds(row, col):
        raise ValueError(f"{label} {(row, col)} is outside the {grid.n_rows} x {grid.n_cols} map")
    return row, col


def astar(map: OccupancyMap | str, start_cell: Cell, goal_cell: Cell, connectivity: int = 4,
          avoid_hazards: bool = True) -> tuple[list[Cell], float] | None:
    """Shortest path on an occupancy grid by A* (Hart, Nilsson & Raphael 1968).

    Moves go to the 4 (``connectivity=4``) or 8 neighbours; a straight step costs
    ``resolution`` and a diagonal one :math:`\\sqrt 2\\cdot` ``resolution`` [m].
    A diagonal may not cut a corner: both cells beside it must be free (the rule
    of :class:`~rlnav_edu.worlds.grid.GridWorld`). The heuristic is the exact
    obstacle-free distance (Manhattan for 4, octile
    :math:`(\\sqrt2 - 1)\\min + \\max` for 8 connectivity), admissible and
    consistent, so the first time the goal is popped its cost is optimal.

    Parameters
    ----------
    map : OccupancyMap or a bundled map name / path (``load_map``)
    start_cell, goal_cell : (row, col)
    connectivity : 4 or 8
    avoid_hazards : bool
        Treat hazard cells (cliffs) as impassable (default), else as free.

    Returns
    -------
    (path, length) or None
        ``path`` is the list of cells from start to goal (both included),
        ``length`` its length [m]; None when the goal cannot be reached.

    Raises
    ------
    ValueError
        Bad connectivity, a cell outside the map, or a start/goal cell that is
        occupied (or a hazard when ``avoid_hazards``).
    """
    grid = load_map(map)
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        raise ValueError(f"connectivity={connectivity!r}; expected 4 or 8")
    start = _checked_cell(grid, start_cell, "start_cell")
    goal = _checked_cell(grid, goal_cell, "goal_cell")
    blocked_array = grid.occupied | grid.hazards if avoid_hazards else grid.occupied
    for label, cell in (("start_cell", start), ("goal_cell", goal)):
        if blocked_array[cell]:
            kind = "occupied" if grid.occupied[cell] else "a hazard"
            raise ValueError(f"{label} {cell} is {kind}; expected a free cell")
    blocked = np.pad(blocked_array, 1, constant_values=True).tolist()
    resolution = grid.resolution
    diagonal_cost = math.sqrt(2.0) * resolution
    steps = [(d_row, d_col, resolution) for d_row, d_col in _STRAIGHT]
    if connectivity == 8:
        steps += [(d_row, d_col, diagonal_cost) for d_row, d_col in _DIAGONAL]
    goal_row, goal_col = goal

    def heuristic(row: int, col: int) -> float:
        d_row, d_col = abs(row - goal_row), abs(col - goal_col)
        if connectivity == 4:
            return (d_row + d_col) * resolution
        return (max(d_row, d_col) - min(d_row, d_col)) * resolution + min(d_row, d_col) * diagonal_cost

    cost = {start: 0.0}
    parent: dict[Cell, Cell] = {}
    closed: set[Cell] = set()
    counter = 0  # FIFO tie-break among equal f, so the heap never compares cells' order by chance
    frontier = [(heuristic(*start), counter, start)]
    while frontier:
        _, _, cell = heapq.heappop(frontier)
        if cell in closed:
            continue
        if cell == goal:
            path = [cell]
            while path[-1] != start:
                path.append(parent[path[-1]])
            path.reverse()
            # Recount the length from the moves (exact multiples of the step costs, no drift
            # from adding 0.05 m hundreds of times).
            n_diagonal = sum(1 for a, b in itertools.pairwise(path) if a[0] != b[0] and a[1] != b[1])
            return path, (len(path) - 1 - n_diagonal) * resolution + n_diagonal * diagonal_cost
        closed.add(cell)
        row, col = cell
        for d_row, d_col, step_cost in steps:
            new_row, new_col = row + d_row, col + d_col
            if blocked[new_row + 1][new_col + 1]:
                continue
            if d_row and d_col and (blocked[new_row + 1][col + 1] or blocked[row + 1][new_col + 1]):
                continue  # no corner cutting
            neighbour = (new_row, new_col)
            new_cost = cost[cell] + step_cost
            if neighbour not in closed and new_cost < cost.get(neighbour, math.inf):
                cost[neighbour] = new_cost
                parent[neighbour] = cell
                counter += 1
                heapq.heappush(frontier, (new_cost + heuristic(new_row, new_col), counter, neighbour))
    return None


# ============================================================ path smoothing
def segment_free(map: OccupancyMap | str, a, b, radius: float) -> bool:
    """True when a disk of ``radius`` [m] swept along the straight segment ``a -> b`` collides nowhere.

    The segment is one straight motion for :func:`rlnav_edu.collision.sweep_arc` (exact up to
    its 0.1 mm tolerance): ``a``, ``b`` are world points (x, y) [m].
    """
    grid = load_map(map)
    ax, ay = (float(v) for v in np.asarray(a, dtype=float).reshape(-1)[:2])
    bx, by = (float(v) for v in np.asarray(b, dtype=float).reshape(-1)[:2])
    length = math.hypot(bx - ax, by - ay)
    pose = (ax, ay, math.atan2(by - ay, bx - ax) if length > 0 else 0.0)
    if length == 0:
        return not bool(collision.disk_collides(grid, (ax, ay), radius))
    _, collided, _ = collision.sweep_arc(grid, pose, length, 0.0, 1.0, radius)
    return not collided


def smooth_path(map: OccupancyMap | str, cells: Sequence[Cell], inflate: float) -> np.ndarray:
    r"""Shortcut a grid path to line-of-sight segments; waypoints in world coordinates [m].

    Greedy string pulling: from the current waypoint :math:`w_k` (the first cell's
    centre), the path's cells are scanned forward while the straight segment from
    :math:`w_k` to the next cell's centre is free for a disk of radius ``inflate``
    (:func:`segment_free`: the footprint plus a margin swept along it, exact on the map);
    the last cell that was visible becomes :math:`w_{k+1}`. A step between neighbouring
    cells is kept even when it is not certified, so the walk always advances. Every segment
    replaces a stretch of the grid path between the same two centres, so by the triangle
    inequality the smoothed path is never longer than the grid path,

    .. math:: \sum_k \lVert w_{k+1} - w_k \rVert \le \sum_i \lVert c_{i+1} - c_i \rVert,

    and it keeps the grid path's first and last cells.

    Parameters
    ----------
    map : OccupancyMap or a bundled map name / path
        The map (not inflated: the disk test does the inflation).
    cells : sequence of (row, col)
        A path of cells, e.g. :func:`astar`'s on the inflated grid.
    inflate : float
        The disk's radius [m] (footprint + margin).

    Returns
    -------
    ndarray of float64, shape (k, 2)
        Waypoints (x, y) [m], from the first cell's centre to the last's; ``k >= 2``
        unless the path is a single cell (``k = 1``).
    """
    grid = load_map(map)
    inflate = float(inflate)
    if not math.isfinite(inflate) or inflate <= 0:
        raise ValueError(f"smooth_path: inflate must be a radius > 0 m, got {inflate!r}")
    path = [tuple(int(v) for v in cell) for cell in cells]
    if not path:
        raise ValueError("smooth_path: cells is empty; expected a path of (row, col) cells")
    rows = np.array([r for r, _ in path])
    cols = np.array([c for _, c in path])
    x, y = grid.cell_to_world(rows, cols)
    points = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=1).reshape(-1, 2)
    waypoints = [0]
    anchor = 0
    while anchor < len(path) - 1:
        reach = anchor + 1
        while reach + 1 < len(path) and segment_free(grid, points[anchor], points[reach + 1], inflate):
            reach += 1
        waypoints.append(reach)
        anchor = reach
    return points[waypoints].copy()
