"""Local goals on a distance field: the per-map tables the guided worlds share.

A *local goal* is the point a fixed look-ahead down the shortest collision-free path
to the goal (:func:`~rlnav_edu.planning.distance_field` on the grid inflated by the
footprint and a margin). :func:`local_goal_table` computes it for every cell at once,
:meth:`GoalTables.local_goal` for one cell when a world first asks (the same cells),
:func:`snap_table` maps a cell the inflated grid blocks to its nearest free one, and
:func:`clearance_table` breaks the ties between equally short paths. The greenhouse
(seed S1) and the hospital lobby (seed S0) read their local goals from these tables
(:func:`goal_tables`: the last goals' tables and every goal's field, packed, kept on the
map) and share the world built on them, :class:`LocalGoalWorld`.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict
from typing import Any

import numpy as np

from rlnav_edu import collision
from rlnav_edu.kinematics import wrap_angle_float
from rlnav_edu.maps import OccupancyMap, load_map
from rlnav_edu.planning import blocked_cells, descent_steps, distance_counts, field_from_counts, free_moves
from rlnav_edu.worlds._checks import non_negative, positive
from rlnav_edu.worlds.nav import NavWorld

__all__ = ["FIELD_STORE_BYTES", "GOAL_TABLES_PER_MAP", "GoalTables", "LocalGoalWorld", "clearance_table",
           "descent_moves", "draw_local_goal", "forget_goal_tables", "goal_tables", "local_goal_table",
           "shared_map", "snap_table"]

#: How many goal cells' :class:`GoalTables` a map keeps per (inflation, look-ahead), least recently
#: used dropped first: about 0.15 MB each on the greenhouse's 124 x 134 cells.
GOAL_TABLES_PER_MAP = 128
#: How many bytes of packed distance fields (:func:`goal_tables`) a map keeps per inflation: 64 MiB,
#: every goal cell of the greenhouse (2 bytes per free cell and goal).
FIELD_STORE_BYTES = 64 * 2**20


def draw_local_goal(frame: np.ndarray, grid_map: OccupancyMap, local_goal) -> np.ndarray:
    """Draw ``local_goal`` (x, y) [m] as an orange dot on a :func:`~rlnav_edu.worlds.nav.render_frame`
    frame of ``grid_map`` (in place; returned)."""
    scale = frame.shape[0] // grid_map.n_rows
    x0, _, _, y1 = grid_map.extent
    pixels = scale / grid_map.resolution
    col = (local_goal[0] - x0) * pixels
    row = (y1 - local_goal[1]) * pixels
    radius = max(2.0, 0.06 * pixels)
    r0, r1 = max(int(row - radius) - 1, 0), min(int(row + radius) + 2, frame.shape[0])
    c0, c1 = max(int(col - radius) - 1, 0), min(int(col + radius) + 2, frame.shape[1])
    if r0 < r1 and c0 < c1:  # only the pixels near the dot (the same ones a full-frame test picks)
        rr, cc = np.mgrid[r0:r1, c0:c1]
        frame[r0:r1, c0:c1][np.hypot(rr + 0.5 - row, cc + 0.5 - col) <= radius] = (240, 140, 30)
    return frame


def snap_table(grid_map: OccupancyMap, radius: float) -> np.ndarray:
    """For every cell, the nearest cell the inflated grid leaves free (flat indices).

    The robot's centre can lie in a cell whose *centre* is closer than ``radius`` to
    an obstacle (the inflated grid blocks it although the disk fits where the robot
    is); such a cell reads the field and the local goal of the nearest unblocked cell
    within 3 cells (Euclidean between centres, the first in row-major order on ties).
    Free cells map to themselves; ``-1`` where none is near. Cached on the map.
    """
    return grid_map.cached(("snap_table", radius), lambda: _nearest_free_cells(grid_map, radius))


def _nearest_free_cells(grid_map: OccupancyMap, radius: float) -> np.ndarray:
    free = ~blocked_cells(grid_map, radius)
    n_rows, n_cols = grid_map.shape
    reach = 3
    padded = np.pad(free, reach, constant_values=False)
    best = np.where(free, 0.0, math.inf)
    table = np.where(free, np.arange(free.size).reshape(free.shape), -1)
    rows, cols = np.indices(free.shape)
    offsets = sorted(
        (dr * dr + dc * dc, dr, dc)
        for dr in range(-reach, reach + 1)
        for dc in range(-reach, reach + 1)
        if (dr or dc) and dr * dr + dc * dc <= reach * reach
    )
    for squared, dr, dc in offsets:
        there = padded[reach + dr : reach + dr + n_rows, reach + dc : reach + dc + n_cols]
        better = there & (squared < best)
        best = np.where(better, squared, best)
        table = np.where(better, (rows + dr) * n_cols + (cols + dc), table)
    table = table.ravel().astype(np.intp)
    table.setflags(write=False)
    return table


def clearance_table(grid_map: OccupancyMap, reach: float = 0.5) -> np.ndarray:
    """Distance [m] from every cell centre to the nearest occupied cell, capped at ``reach``
    (:func:`rlnav_edu.collision.distance_to_obstacles`); cached on the map. The local goal's
    tie-break: of the equally short paths, the one farthest from the rows."""

    def build() -> np.ndarray:
        rows, cols = np.indices(grid_map.shape)
        x, y = grid_map.cell_to_world(rows, cols)
        table = collision.distance_to_obstacles(grid_map, np.stack([x, y], axis=-1), reach).reshape(
            grid_map.shape
        )
        table.setflags(write=False)
        return table

    return grid_map.cached(("cell_clearance", reach), build)


def local_goal_table(
    field: np.ndarray, resolution: float, look_ahead: float, prefer: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    r"""For every cell, the cell reached by walking ``look_ahead`` [m] down the field.

    From cell :math:`c` the shortest path to the goal is followed
    (:func:`~rlnav_edu.planning.descent_steps`) until it has covered at least
    ``look_ahead`` metres or reached the goal; that cell is :math:`c`'s *local
    goal* -- the aisle's exit, the headland corner, the next aisle's mouth (S1
    section 11.1's "exit of a row or the right row to go in a corridor"). Grid paths
    are rarely unique; ``prefer`` (the clearance of each cell, :func:`clearance_table`)
    breaks the ties, so of the equally short paths the walk takes the one farthest
    from the rows instead of one that hugs them. All cells walk in lockstep, so the
    table costs about ``look_ahead / resolution`` numpy passes per episode and a step
    reads it in O(1).

    Returns
    -------
    target : ndarray of intp, shape (n_rows * n_cols,)
        Flat index of the local goal; ``-1`` where the field is infinite.
    along : ndarray of float64, same shape
        Path length [m] from the cell to its local goal (``>= look_ahead`` unless
        the goal came first).
    """
    next_cell, step_length = descent_steps(field, resolution, prefer=prefer)
    n = next_cell.size
    target = np.arange(n, dtype=np.intp)
    along = np.zeros(n)
    reachable = np.isfinite(field.ravel())
    active = reachable & (next_cell >= 0)
    # Every step is at least one cell long, so this many passes always suffice.
    smallest = float(step_length[step_length > 0].min()) if np.any(step_length > 0) else 1.0
    for _ in range(math.ceil(look_ahead / smallest) + 1):
        if not active.any():
            break
        moving = np.flatnonzero(active)
        along[moving] += step_length[target[moving]]
        target[moving] = next_cell[target[moving]]
        active[moving] = (along[moving] < look_ahead) & (next_cell[target[moving]] >= 0)
    target[~reachable] = -1
    return target, along


_MAPS: dict[str, OccupancyMap] = {}


def shared_map(map: OccupancyMap | str) -> OccupancyMap:
    """One :class:`OccupancyMap` per bundled name and process: maps are immutable, and their
    per-map tables (inflation, clearance, snapping) are cached on the map object, so every
    world of a process shares them instead of rebuilding them (seconds) per env."""
    if isinstance(map, OccupancyMap):
        return map
    shared = _MAPS.get(str(map))
    if shared is None:
        shared = _MAPS[str(map)] = load_map(map)
    return shared


class _Descent:
    """What a walk down any field of one map needs (:func:`descent_moves`): every cell's moves
    ``((neighbour, length [m]), ...)`` in :func:`~rlnav_edu.planning.descent_steps`' order, the
    tie-break score of every cell (:func:`clearance_table`), the look-ahead [m] and the walk's
    bound on its steps (``ceil(look_ahead / resolution) + 1``, :func:`local_goal_table`'s)."""

    __slots__ = ("look_ahead", "moves", "passes", "prefer", "resolution")

    def __init__(self, moves: list, prefer: list, resolution: float, look_ahead: float) -> None:
        self.moves, self.prefer = moves, prefer
        self.resolution, self.look_ahead = resolution, look_ahead
        self.passes = math.ceil(look_ahead / resolution) + 1


def descent_moves(grid_map: OccupancyMap, plan_radius: float, look_ahead: float) -> _Descent:
    """The moves of :func:`~rlnav_edu.planning.free_moves` on the grid inflated by ``plan_radius`` [m],
    grouped per cell as lists for :class:`GoalTables`' walks, with the tie-break scores; built once
    per map and inflation (cached on the map) and shared by every look-ahead."""

    def build() -> tuple[list, list]:
        source, target, diagonal = free_moves(grid_map, 8, plan_radius)
        h = float(grid_map.resolution)
        lengths = np.where(diagonal, math.sqrt(2.0) * h, h).tolist()
        moves: list[tuple[tuple[int, float], ...]] = [()] * (grid_map.n_rows * grid_map.n_cols)
        starts = [*np.flatnonzero(np.r_[True, source[1:] != source[:-1]]).tolist(), source.size]
        targets = target.tolist()
        for begin, end in itertools.pairwise(starts):
            moves[int(source[begin])] = tuple(zip(targets[begin:end], lengths[begin:end]))
        return moves, clearance_table(grid_map).reshape(-1).tolist()

    moves, prefer = grid_map.cached(("descent_moves", float(plan_radius)), build)
    return _Descent(moves, prefer, float(grid_map.resolution), float(look_ahead))


class GoalTables:
    """The tables of one goal cell: its distance field, and each cell's local goal when first asked.

    A step needs the local goal of the cell the robot is in, and an episode visits a few
    dozen cells, so :meth:`local_goal` walks down the field from one cell at a time and
    remembers what it found (the next cell of each cell walked, the local goal of each
    cell asked) instead of building the whole table (:attr:`targets`) at every reset.
    The walk is :func:`local_goal_table`'s for one cell, with the same floating-point
    operations in the same order, so both give the same cells (tested on every cell).

    Attributes
    ----------
    goal_cell : (int, int)
        The goal's cell (row, col).
    field : ndarray of float64, shape (n_rows, n_cols)
        :func:`~rlnav_edu.planning.distance_field` to the goal cell on the grid inflated by the
        planning radius [m] (``inf`` where blocked or unreachable).
    """

    __slots__ = ("_descent", "_next", "_starts", "_table", "_targets", "field", "field_at", "goal_cell")

    def __init__(self, goal_cell: tuple[int, int], field: np.ndarray, descent: _Descent | None) -> None:
        field.setflags(write=False)
        self.goal_cell, self.field, self._descent = goal_cell, field, descent
        # a memoryview: a step reads one entry as a Python float, faster than numpy indexing.
        self.field_at = memoryview(field.reshape(-1))
        self._next: dict[int, tuple[int, float]] = {}
        self._targets: dict[int, int] = {}
        self._starts: dict[float, np.ndarray] = {}
        self._table: np.ndarray | None = None

    def __reduce__(self):  # memoryviews do not pickle: a copy (a world shipped to a process) rebuilds them
        return GoalTables, (self.goal_cell, self.field, self._descent)

    def step(self, cell: int) -> tuple[int, float]:
        """:func:`~rlnav_edu.planning.descent_steps` at one cell: ``(next cell, step length [m])``,
        ``(-1, 0.0)`` at the goal and where the field is infinite."""
        found = self._next.get(cell)
        if found is not None:
            return found
        field, descent = self.field_at, self._descent
        here = field[cell]
        best, length, best_score = -1, 0.0, -math.inf
        if 0 < here < math.inf:
            moves = descent.moves[cell]
            # descent_steps' rule: of the moves within 1e-9 m of the shortest, the clearest, then the first
            bound = min([field[neighbour] + step for neighbour, step in moves]) + 1e-9
            prefer = descent.prefer
            for neighbour, step in moves:
                candidate = field[neighbour] + step
                if candidate <= bound and candidate < math.inf and prefer[neighbour] > best_score:
                    best, length, best_score = neighbour, step, prefer[neighbour]
        found = self._next[cell] = (best, length)
        return found

    def local_goal(self, cell: int) -> int:
        """Flat index of ``cell``'s local goal, ``look_ahead`` [m] down the field (-1: unreachable)."""
        target = self._targets.get(cell)
        if target is None:
            target = self._targets[cell] = self._walk(cell)
        return target

    def _walk(self, cell: int) -> int:
        if self._descent is None or not self.field_at[cell] < math.inf:
            return -1
        look_ahead = self._descent.look_ahead
        target, along = cell, 0.0
        following, length = self.step(target)
        for _ in range(self._descent.passes):
            if following < 0 or along >= look_ahead:
                break
            along += length
            target = following
            following, length = self.step(target)
        return target

    @property
    def targets(self) -> np.ndarray:
        """Flat index of every cell's local goal (:func:`local_goal_table`, built on first use; read-only)."""
        if self._table is None:
            if self._descent is None:
                table = np.full(self.field.size, -1, dtype=np.intp)
            else:
                table, _ = local_goal_table(self.field, self._descent.resolution, self._descent.look_ahead,
                                            prefer=np.reshape(self._descent.prefer, self.field.shape))
            table.setflags(write=False)
            self._table = table
        return self._table

    def cells_at_least(self, distance: float) -> np.ndarray:
        """Flat indices (ascending) of the cells ``distance`` [m] or more from the goal by path."""
        cells = self._starts.get(distance)
        if cells is None:
            flat = self.field.reshape(-1)
            cells = self._starts[distance] = np.flatnonzero(np.isfinite(flat) & (flat >= distance))
            cells.setflags(write=False)
        return cells


class _FieldStore:
    """The distance fields of the goals a map has seen, as their move counts (two bytes per free cell).

    :func:`~rlnav_edu.planning.distance_counts` gives every reachable cell's counts ``(n_s, n_d)``
    of straight and diagonal moves; they are kept packed as ``n_s * base + n_d`` (``base`` one more
    than the largest ``n_d``) in ``uint16`` (``uint32`` if they do not fit), ``base``'s largest value
    marking an unreachable cell, and unpacked into the same float64 field
    (:func:`~rlnav_edu.planning.field_from_counts`). Past :data:`FIELD_STORE_BYTES`, the goal
    used least recently is dropped.
    """

    def __init__(self, grid_map: OccupancyMap, plan_radius: float) -> None:
        self.grid_map, self.plan_radius = grid_map, plan_radius
        self.cells = np.flatnonzero(~blocked_cells(grid_map, plan_radius).reshape(-1))
        self.position = np.full(grid_map.n_rows * grid_map.n_cols, -1, dtype=np.intp)
        self.position[self.cells] = np.arange(self.cells.size)
        self.packed: OrderedDict[tuple[int, int], tuple[np.ndarray, int]] = OrderedDict()
        self.nbytes = 0

    def field(self, goal_cell: tuple[int, int]) -> np.ndarray:
        """The :func:`~rlnav_edu.planning.distance_field` of ``goal_cell`` on the inflated grid."""
        entry = self.packed.get(goal_cell)
        if entry is not None:
            self.packed.move_to_end(goal_cell)
            return self._unpack(*entry)
        cells, n_straight, n_diagonal = distance_counts(self.grid_map, goal_cell, 8, self.plan_radius)
        self._keep(goal_cell, cells, n_straight, n_diagonal)
        return field_from_counts(self.grid_map, cells, n_straight, n_diagonal)

    def _keep(self, goal_cell, cells, n_straight, n_diagonal) -> None:
        base = int(n_diagonal.max()) + 1
        codes = n_straight * base + n_diagonal
        dtype = np.uint16 if int(codes.max()) < np.iinfo(np.uint16).max else np.uint32
        packed = np.full(self.cells.size, np.iinfo(dtype).max, dtype=dtype)
        packed[self.position[cells]] = codes
        self.packed[goal_cell] = (packed, base)
        self.nbytes += packed.nbytes
        while self.nbytes > FIELD_STORE_BYTES and len(self.packed) > 1:
            dropped, _ = self.packed.popitem(last=False)[1]
            self.nbytes -= dropped.nbytes

    def _unpack(self, packed: np.ndarray, base: int) -> np.ndarray:
        cells = self.cells
        unreachable = packed == np.iinfo(packed.dtype).max
        if unreachable.any():
            cells, packed = cells[~unreachable], packed[~unreachable]
        n_straight, n_diagonal = np.divmod(packed, base)
        return field_from_counts(self.grid_map, cells, n_straight, n_diagonal)


def goal_tables(grid_map: OccupancyMap, goal_cell: tuple[int, int], plan_radius: float,
                look_ahead: float) -> GoalTables:
    """The :class:`GoalTables` of ``goal_cell`` for a planner inflated by ``plan_radius`` [m] and a local
    goal ``look_ahead`` [m] ahead.

    Two caches on the map keep a goal that comes back cheap: the tables of the
    :data:`GOAL_TABLES_PER_MAP` goal cells used last, and the fields of every goal seen, packed
    (:class:`_FieldStore`, up to :data:`FIELD_STORE_BYTES`: the greenhouse's 5,224 goal cells
    take about 55 MB). Both drop the goal used least recently first, so memory stays bounded.

    Raises ValueError (from :func:`~rlnav_edu.planning.distance_field`) when the inflated grid
    blocks the goal cell.
    """
    recent = grid_map.cached(("local_goal_tables", float(plan_radius), float(look_ahead)), OrderedDict)
    tables = recent.get(goal_cell)
    if tables is not None:
        recent.move_to_end(goal_cell)
        return tables
    radius = float(plan_radius)
    store = grid_map.cached(("goal_fields", radius), lambda: _FieldStore(grid_map, radius))
    field = store.field(goal_cell)
    descent = descent_moves(grid_map, plan_radius, look_ahead)
    tables = recent[goal_cell] = GoalTables(goal_cell, field, descent)
    while len(recent) > GOAL_TABLES_PER_MAP:
        recent.popitem(last=False)
    return tables


def forget_goal_tables(grid_map: OccupancyMap) -> int:
    """Drop every goal's tables and packed field that :func:`goal_tables` keeps on ``grid_map`` (its
    memory back; the next reset with each goal plans again). Returns the number of goals dropped."""
    dropped = 0
    for key in grid_map.cached_keys():
        if key[0] == "local_goal_tables":
            recent = grid_map.cached(key, OrderedDict)
            dropped += len(recent)
            recent.clear()
        elif key[0] == "goal_fields":
            store = grid_map.cached(key, lambda: None)
            dropped += len(store.packed)
            store.packed.clear()
            store.nbytes = 0
    return dropped


def _cell_centres(grid_map: OccupancyMap) -> tuple[list[float], list[float]]:
    """x and y [m] of every cell's centre, in flat (row-major) order, as lists (cached on the map)."""

    def build() -> tuple[list[float], list[float]]:
        cells = np.arange(grid_map.n_rows * grid_map.n_cols)
        x, y = grid_map.cell_to_world(*np.divmod(cells, grid_map.n_cols))
        return x.tolist(), y.tolist()

    return grid_map.cached(("cell_centres",), build)


class LocalGoalWorld(NavWorld):
    r"""A :class:`~rlnav_edu.worlds.nav.NavWorld` guided by a local goal on a distance field to its goal.

    What the greenhouse (:class:`~rlnav_edu.worlds.greenhouse.Greenhouse`) and the hospital lobby
    (:class:`~rlnav_edu.worlds.hospital.HospitalLobby`) share; each adds its map, robot,
    observation layout, start draws and held-out set. Whenever the pose changes
    (:meth:`locate`), the robot's cell -- snapped to the nearest cell the planner leaves free
    (:func:`snap_table`) -- gives :attr:`local_goal` (its :func:`local_goal_table` entry),
    :attr:`path_distance` (the field there) and the local goal's bearing. The step reward is

    .. math:: r_t = \begin{cases} r_{col} & \text{collision} \\ r_{goal} & \text{goal reached} \\
              -c_h |e_l| / \pi - c_s - c_{clear}(\ell) + k (D(p_{t-1}) - D(p_t)) & \text{else}
              \end{cases}

    with ``e_l`` the bearing of the local goal (S1 section 11.4.2's heading term), ``D`` the
    distance field to the goal [m] and ``k`` = ``progress`` [1/m] (the progress term telescopes:
    a loop earns nothing; Ng, Harada & Russell 1999) and ``c_clear`` NavWorld's clearance
    penalty. :attr:`path_length` accumulates the centre path driven [m] (SPL's denominator).
    ``info`` adds ``local_goal``, ``path_distance``, ``shortest_path`` (the field at the start)
    and ``path_length`` to NavWorld's keys.

    Parameters
    ----------
    map : OccupancyMap
    look_ahead : float
        The local goal's distance along the path [m].
    margin : float
        Planner inflation beyond the footprint [m].
    progress : float
        The shaping coefficient ``k`` [1/m] (0 turns it off).
    **kwargs
        :class:`~rlnav_edu.worlds.nav.NavWorld`'s keywords.
    """

    def __init__(self, map: OccupancyMap, *, look_ahead: float, margin: float, progress: float,
                 **kwargs: Any) -> None:
        super().__init__(map, **kwargs)
        name = type(self).__name__
        self.look_ahead = positive(name, look_ahead, "look_ahead", "m")
        self.margin = non_negative(name, margin, "margin", "a clearance >= 0 m")
        self.progress = non_negative(name, progress, "progress", "a finite number >= 0 [1/m]")
        #: The planner's inflation [m]: the footprint plus the safety margin.
        self.plan_radius = self.radius + self.margin
        self._snap_list = snap_table(self.map, self.plan_radius).tolist()
        self._cell_x, self._cell_y = _cell_centres(self.map)
        x0, y0 = self.map.origin
        self._grid = (float(x0), float(y0), float(self.map.resolution), *self.map.shape)
        no_field = np.full(self.map.shape, math.inf)
        self._tables = GoalTables((-1, -1), no_field, None)
        self.local_goal = np.zeros(2)
        self._bearing = 0.0
        self._local_distance = 0.0
        self.path_distance = math.inf
        self.shortest_path = math.inf
        self.path_length = 0.0

    # ------------------------------------------------------------ tables
    def _use_goal(self, goal_xy) -> None:
        """Read the tables of ``goal_xy``'s cell (:func:`goal_tables`; nothing to do for the same cell)."""
        x0, y0, resolution, n_rows, _ = self._grid   # = map.world_to_cell, without its numpy calls
        cell = (n_rows - 1 - math.floor((float(goal_xy[1]) - y0) / resolution),
                math.floor((float(goal_xy[0]) - x0) / resolution))
        if cell == self._tables.goal_cell:
            return
        try:
            self._tables = goal_tables(self.map, cell, self.plan_radius, self.look_ahead)
        except ValueError:
            raise ValueError(
                f"{type(self).__name__}: goal {tuple(float(v) for v in goal_xy)} lies in a cell the "
                f"footprint (radius {self.radius} m) with its {self.margin} m margin cannot occupy; "
                "choose a goal farther from the obstacles"
            ) from None

    def _cell_index(self, x: float, y: float) -> int:
        """Flat index of the cell holding (x, y) [m], or -1 outside the map."""
        x0, y0, resolution, n_rows, n_cols = self._grid
        row = n_rows - 1 - math.floor((y - y0) / resolution)
        col = math.floor((x - x0) / resolution)
        return row * n_cols + col if 0 <= row < n_rows and 0 <= col < n_cols else -1

    def _field_at(self, x: float, y: float) -> float:
        """The field [m] at (x, y) (its cell snapped), ``inf`` where none is near."""
        cell = self._cell_index(x, y)
        snapped = self._snap_list[cell] if cell >= 0 else -1
        return self._tables.field_at[snapped] if snapped >= 0 else math.inf

    @property
    def field(self) -> np.ndarray:
        """The distance field to this episode's goal [m] (read-only; ``inf`` where blocked or unreachable)."""
        return self._tables.field

    @property
    def local_goal_cells(self) -> np.ndarray:
        """Flat index (``row * n_cols + col``) of every cell's local goal (read-only; -1: unreachable)."""
        return self._tables.targets

    # ------------------------------------------------------------ phases
    def put(self, start, goal) -> None:
        """NavWorld's placement on the goal's tables; also zero :attr:`path_length` and set
        :attr:`shortest_path` (ValueError when the start cannot reach the goal)."""
        self._use_goal(goal)
        self.path_length = 0.0
        self.path_distance = math.inf  # set by locate
        super().put(start, goal)
        self.shortest_path = self.path_distance
        if not math.isfinite(self.shortest_path):
            raise ValueError(
                f"{type(self).__name__}: start {tuple(np.asarray(start, float))} cannot reach goal "
                f"{tuple(np.asarray(goal, float))} (the footprint does not fit along any path)"
            )

    def locate(self) -> None:
        """:attr:`local_goal`, :attr:`path_distance` and the local goal's bearing at the current pose."""
        x, y, theta = self.pose.tolist()
        cell = self._cell_index(x, y)
        snapped = self._snap_list[cell] if cell >= 0 else -1
        target = self._tables.local_goal(snapped) if snapped >= 0 else -1
        if target >= 0:  # the cell reaches the goal
            lx, ly = self._cell_x[target], self._cell_y[target]
            self.path_distance = self._tables.field_at[snapped]
        else:  # off the field (not for poses the disk can occupy): aim at the goal itself
            lx, ly = self.goal_xy.tolist()
        self.local_goal = np.array([lx, ly])
        self._bearing = wrap_angle_float(math.atan2(ly - y, lx - x) - theta)
        self._local_distance = math.hypot(lx - x, ly - y)

    def move(self, a) -> bool:
        self._before_xy = (float(self.pose[0]), float(self.pose[1]))
        self._previous_path_distance = self.path_distance
        return super().move(a)

    def outcome(self, a, collided: bool):
        obs, _, terminated, truncated, info = super().outcome(a, collided)
        config = self.reward_config
        if collided:
            before_x, before_y = self._before_xy
            self.path_length += math.hypot(self.pose[0] - before_x, self.pose[1] - before_y)
            reward = config.collision
        else:
            self.path_length += self._path_length(a)
            if info["is_success"]:
                reward = config.goal
            else:
                reward = (-config.heading * abs(self._bearing) / math.pi - config.step
                          - self._clearance_penalty()
                          + self.progress * (self._previous_path_distance - self.path_distance))
        info.update(self._extra_info())
        return obs, float(reward), terminated, truncated, info

    def reset_info(self) -> dict[str, Any]:
        info = super().reset_info()
        info.update(self._extra_info())
        return info

    def _extra_info(self) -> dict[str, Any]:
        return {"local_goal": self.local_goal.copy(), "path_distance": self.path_distance,
                "shortest_path": self.shortest_path, "path_length": self.path_length}

    def _map_frame(self) -> np.ndarray:
        """NavWorld's map frame with the local goal drawn as an orange dot."""
        return draw_local_goal(super()._map_frame(), self.map, self.local_goal)
