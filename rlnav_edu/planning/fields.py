r"""Distance fields on an occupancy grid: the shortest-path distance from every cell to a goal.

* :func:`distance_field_reference` — Dijkstra (1959) from the goal, one cell at a time with
  a heap: the algorithm as a textbook writes it, and the twin the fast version is tested
  against;
* :func:`distance_field` — the same field, bit for bit, by scipy's compiled Dijkstra on a
  graph of the free cells built once per map (about 40x faster on the greenhouse, so a
  world can afford a new goal every episode);
* :func:`free_moves` — the moves both search: the 4 straight neighbours and the 4
  diagonals that cut no corner;
* :func:`descent_steps` and :func:`field_path` — walk down a field to its goal.

Every path on the grid is :math:`n_s` straight moves of length :math:`h` and :math:`n_d`
diagonal ones of length :math:`\sqrt 2 h`, so its length is :math:`(n_s + \sqrt 2\, n_d)\,h`.
Both versions find the shortest path's counts :math:`(n_s, n_d)` and compute every value
once from them as ``n_s * h + n_d * (sqrt(2) * h)`` — never by adding up hundreds of step
lengths, whose rounding would depend on the order of the additions. The counts of the
optimum are unique (:math:`\sqrt 2` is irrational, so two different counts never give the
same length), which is why two different algorithms can agree to the last bit.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from rlnav_edu import collision
from rlnav_edu.maps import OccupancyMap, load_map
from rlnav_edu.planning.paths import _DIAGONAL, _STRAIGHT, Cell, _checked_cell

__all__ = [
    "blocked_cells",
    "descent_steps",
    "distance_counts",
    "distance_field",
    "distance_field_reference",
    "field_from_counts",
    "field_path",
    "free_moves",
]

#: Neighbour offsets (d_row, d_col) in the order every search here tries them: the four
#: straight moves, then the four diagonals (as :func:`~rlnav_edu.planning.astar`).
_MOVES = _STRAIGHT + _DIAGONAL
_ROOT2 = math.sqrt(2.0)


def blocked_cells(grid: OccupancyMap, inflate: float) -> np.ndarray:
    """Cells a path may not enter, bool (n_rows, n_cols): occupied or hazards, and with
    ``inflate > 0`` [m] every cell that :func:`rlnav_edu.collision.inflate` blocks (cached
    on the map per radius; read-only)."""
    if inflate == 0:
        return grid.occupied | grid.hazards

    def build() -> np.ndarray:
        blocked = collision.inflate(grid, inflate).occupied | grid.hazards
        blocked.setflags(write=False)
        return blocked

    return grid.cached(("blocked_cells", inflate), build)


def free_moves(map: OccupancyMap | str, connectivity: int = 8,
               inflate: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every move a path may make on the grid, as three read-only arrays of equal length.

    A move goes from a free cell to one of its 4 straight neighbours or, for
    ``connectivity=8``, to a diagonal one whose two side cells are free too (no corner
    cutting, the rule of :func:`~rlnav_edu.planning.astar`); blocked cells are those of
    :func:`blocked_cells` with ``inflate`` [m]. Cells are flat indices ``row * n_cols + col``.

    Returns
    -------
    source, target : ndarray of intp
        The move's cells, sorted by ``source`` and, for one source, in the order
        straight (up, right, down, left) then diagonal (up-right, down-right, down-left,
        up-left): the order in which :func:`descent_steps` breaks its ties.
    diagonal : ndarray of bool
        True for a diagonal move (length :math:`\\sqrt 2 h`), False for a straight one (``h``).
    """
    grid = load_map(map)
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        raise ValueError(f"free_moves: connectivity={connectivity!r}; expected 4 or 8")
    inflate = float(inflate)

    def build():
        free = np.pad(~blocked_cells(grid, inflate), 1, constant_values=False)
        n_cols = grid.n_cols
        cells = np.flatnonzero(free[1:-1, 1:-1])
        rows, cols = np.divmod(cells, n_cols)
        rows, cols = rows + 1, cols + 1  # in the padded grid
        sources, targets, diagonals = [], [], []
        for d_row, d_col in (_MOVES if connectivity == 8 else _STRAIGHT):
            allowed = free[rows + d_row, cols + d_col]
            if d_row and d_col:
                allowed &= free[rows + d_row, cols] & free[rows, cols + d_col]
            sources.append(cells[allowed])
            targets.append(cells[allowed] + d_row * n_cols + d_col)
            diagonals.append(np.full(int(allowed.sum()), bool(d_row and d_col)))
        source = np.concatenate(sources)
        order = np.argsort(source, kind="stable")  # by cell, each cell's moves in move order
        arrays = (source[order], np.concatenate(targets)[order], np.concatenate(diagonals)[order])
        for array in arrays:
            array.setflags(write=False)
        return arrays

    return grid.cached(("free_moves", inflate, connectivity), build)


def _field_inputs(name: str, map, goal_cell, connectivity, inflate):
    """The checked (grid, goal cell, inflation) of a distance field, with the errors both versions raise."""
    grid = load_map(map)
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        raise ValueError(f"{name}: connectivity={connectivity!r}; expected 4 or 8")
    inflate = float(inflate)
    if not math.isfinite(inflate) or inflate < 0:
        raise ValueError(f"{name}: inflate must be a radius >= 0 m, got {inflate!r}")
    goal = _checked_cell(grid, goal_cell, "goal_cell")
    if blocked_cells(grid, inflate)[goal]:
        what = "occupied" if grid.occupied[goal] else "a hazard" if grid.hazards[goal] else \
            f"within {inflate:g} m of an obstacle (blocked by the inflation)"
        raise ValueError(f"{name}: goal_cell {goal} is {what}; expected a free cell")
    return grid, goal, inflate


def distance_field_reference(map: OccupancyMap | str, goal_cell: Cell, connectivity: int = 8,
                             inflate: float = 0.0) -> np.ndarray:
    r"""Shortest path length [m] from every cell to ``goal_cell``: Dijkstra (1959), the readable twin.

    .. math:: D(g) = 0, \qquad D(c) = \min_{c' \in N(c)} \bigl[\,\ell(c, c') + D(c')\bigr]

    The heap holds the cells reached so far by the length of their best path; the
    shortest one is final when it comes off the heap (every move has a positive length),
    and its neighbours are offered a path one move longer. A path is kept as its counts
    of straight and diagonal moves, and its length in cells is :math:`n_s + \sqrt 2 n_d`.
    Same arguments, result and errors as :func:`distance_field`, which it equals bit for bit.
    """
    grid, goal, inflate = _field_inputs("distance_field_reference", map, goal_cell, connectivity, inflate)
    field = np.full(grid.shape, math.inf)
    h = grid.resolution
    for (row, col), (n_s, n_d) in _dijkstra_counts(grid, goal, connectivity, inflate).items():
        field[row, col] = n_s * h + n_d * (_ROOT2 * h)
    return field


def _dijkstra_counts(grid: OccupancyMap, goal: Cell, connectivity: int, inflate: float) -> dict:
    """Dijkstra from ``goal``: every reachable cell -> (n_s, n_d) of its shortest path."""
    blocked = blocked_cells(grid, inflate).tolist()
    n_rows, n_cols = grid.shape
    moves = [(d_row, d_col, 1, 0) for d_row, d_col in _STRAIGHT]  # (d_row, d_col, +n_s, +n_d)
    if connectivity == 8:
        moves += [(d_row, d_col, 0, 1) for d_row, d_col in _DIAGONAL]
    counts = {goal: (0, 0)}  # cell -> (n_s, n_d) of the best path found so far
    best = {goal: 0.0}  # cell -> that path's length in cells, n_s + sqrt(2) n_d
    done = set()
    heap = [(0.0, goal)]
    while heap:
        _, cell = heapq.heappop(heap)
        if cell in done:
            continue  # an older, longer entry of a cell already final
        done.add(cell)
        row, col = cell
        for d_row, d_col, d_straight, d_diagonal in moves:
            r, c = row + d_row, col + d_col
            if not (0 <= r < n_rows and 0 <= c < n_cols) or blocked[r][c]:
                continue
            if d_diagonal and (blocked[r][col] or blocked[row][c]):
                continue  # no corner cutting
            n_s, n_d = counts[cell][0] + d_straight, counts[cell][1] + d_diagonal
            length = n_s + _ROOT2 * n_d
            if (r, c) not in done and length < best.get((r, c), math.inf):
                counts[(r, c)], best[(r, c)] = (n_s, n_d), length
                heapq.heappush(heap, (length, (r, c)))
    return counts


# The fast version's diagonal weight: M / 2**31 with M the odd integer nearest sqrt(2) 2**31.
_SCALE_BITS = 31
_SCALE = 1 << _SCALE_BITS
_M = 2 * math.floor(_ROOT2 * _SCALE / 2) + 1
_DIAGONAL_WEIGHT = _M / _SCALE
_M_INVERSE = pow(_M, -1, _SCALE)
#: The largest graph (free cells) on which :func:`distance_field`'s weight ranks every pair of
#: paths as sqrt(2) does: n**2 (1 + sqrt 2) < 2**31. Larger maps use the reference.
_MAX_FAST_CELLS = math.isqrt(int(_SCALE / (1 + _ROOT2)))


def _field_graph(grid: OccupancyMap, connectivity: int, inflate: float):
    """(cells, node_of, matrix): the free cells, their node numbers (-1 when blocked) and scipy's
    sparse graph of :func:`free_moves` (straight weight 1, diagonal weight ``_DIAGONAL_WEIGHT``),
    cached on the map; ``None`` on a map of more than ``_MAX_FAST_CELLS`` free cells."""

    def build():
        from scipy.sparse import csr_array  # imported here: only a world that plans pays for scipy

        cells = np.flatnonzero(~blocked_cells(grid, inflate).reshape(-1))
        if cells.size > _MAX_FAST_CELLS:
            return None
        source, target, diagonal = free_moves(grid, connectivity, inflate)
        node_of = np.full(grid.n_rows * grid.n_cols, -1, dtype=np.intp)
        node_of[cells] = np.arange(cells.size)
        weights = np.where(diagonal, _DIAGONAL_WEIGHT, 1.0)
        matrix = csr_array((weights, (node_of[source], node_of[target])), shape=(cells.size, cells.size))
        return cells, node_of, matrix

    return grid.cached(("distance_field_graph", inflate, connectivity), build)


def distance_field(map: OccupancyMap | str, goal_cell: Cell, connectivity: int = 8,
                   inflate: float = 0.0) -> np.ndarray:
    r"""Shortest path length [m] from every cell to ``goal_cell``: Dijkstra (1959) from the goal.

    The moves are :func:`free_moves`: the 4 straight neighbours (cost ``resolution``)
    and, for ``connectivity=8``, the 4 diagonals (cost :math:`\sqrt 2\cdot` ``resolution``)
    that do not cut a corner; occupied and hazard cells are impassable. The moves are
    symmetric, so the field read at a cell is also the length of the shortest path *to*
    the goal, and it obeys the Bellman equation

    .. math:: D(g) = 0, \qquad D(c) = \min_{c' \in N(c)} \bigl[\,\ell(c, c') + D(c')\bigr],

    which :func:`descent_steps` follows downhill. Each value is computed once from the
    shortest path's move counts (the module's note), so
    ``distance_field(m, g)[s] == astar(m, s, g, 8)[1]`` and
    ``distance_field(m, g) == distance_field_reference(m, g)`` bit for bit.

    How it is fast: scipy's compiled Dijkstra (``scipy.sparse.csgraph.dijkstra``) on the
    graph of free cells, built once per map. A compiled search adds floating-point weights
    along each path, so the diagonal gets the weight :math:`w = M / 2^{31}`, :math:`M` the
    odd integer nearest :math:`\sqrt 2 \cdot 2^{31}`. Every length :math:`n_s + w\, n_d` is
    then a multiple of :math:`2^{-31}`, exact in float64, and the counts come back from
    the integer :math:`2^{31} D = 2^{31} n_s + M n_d`:
    :math:`n_d = (2^{31} D \bmod 2^{31})\, M^{-1} \bmod 2^{31}` (``M`` is odd, so it has an
    inverse modulo :math:`2^{31}`) and :math:`n_s = (2^{31} D - M n_d) / 2^{31}`. And :math:`w`
    ranks paths exactly as :math:`\sqrt 2` does: two simple paths on a graph of ``n`` cells
    differ in counts by integers :math:`(p, q)` below ``n``, their lengths by
    :math:`|p + \sqrt 2 q| \ge 1 / |p - \sqrt 2 q| > 1/((1 + \sqrt 2) n)` (because
    :math:`p^2 - 2 q^2` is a nonzero integer), and swapping :math:`\sqrt 2` for :math:`w` moves
    that difference by less than :math:`n\, 2^{-31}` -- smaller whenever
    :math:`(1 + \sqrt 2) n^2 < 2^{31}`, i.e. up to 29,824 free cells (the greenhouse has
    5,224, the hospital 14,616); a larger map falls back on :func:`distance_field_reference`.

    Parameters
    ----------
    map : OccupancyMap or a bundled map name / path
    goal_cell : (row, col)
    connectivity : 4 or 8
    inflate : float
        A robot radius [m]: first block every cell that
        :func:`rlnav_edu.collision.inflate` blocks (the cells whose centre a disk of
        this radius cannot occupy), so the field is the configuration-space distance
        of that disk and equals ``astar(collision.inflate(map, inflate), cell, goal_cell,
        connectivity)``'s length. ``0`` plans on the plain map.

    Returns
    -------
    ndarray of float64, shape ``map.shape``
        Path length [m] to the goal; ``inf`` at blocked and unreachable cells.

    Raises
    ------
    ValueError
        Bad connectivity or inflation, a goal outside the map, or a blocked goal.
    """
    grid, goal, inflate = _field_inputs("distance_field", map, goal_cell, connectivity, inflate)
    return field_from_counts(grid, *_counts(grid, goal, connectivity, inflate))


def distance_counts(map: OccupancyMap | str, goal_cell: Cell, connectivity: int = 8,
                    inflate: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The move counts behind :func:`distance_field`: ``(cells, n_straight, n_diagonal)``.

    ``cells`` are the flat indices (``row * n_cols + col``, ascending) of the cells that
    reach the goal, and ``n_straight[i]``, ``n_diagonal[i]`` the numbers of straight and
    diagonal moves of the shortest path from ``cells[i]`` (int64); the field is
    :func:`field_from_counts` of them. Same arguments and errors as :func:`distance_field`.
    A world that keeps the fields of many goals keeps these (two small integers per cell).
    """
    grid, goal, inflate = _field_inputs("distance_counts", map, goal_cell, connectivity, inflate)
    return _counts(grid, goal, connectivity, inflate)


def field_from_counts(map: OccupancyMap | str, cells: np.ndarray, n_straight: np.ndarray,
                      n_diagonal: np.ndarray) -> np.ndarray:
    """The distance field [m], shape ``map.shape``: ``n_s h + n_d (sqrt(2) h)`` at ``cells``
    (flat indices), ``inf`` elsewhere (:func:`distance_counts`' three arrays)."""
    grid = load_map(map)
    h = grid.resolution
    field = np.full(grid.n_rows * grid.n_cols, math.inf)
    field[cells] = n_straight * h + n_diagonal * (_ROOT2 * h)
    return field.reshape(grid.shape)


def _counts(grid: OccupancyMap, goal: Cell, connectivity: int, inflate: float):
    graph = _field_graph(grid, connectivity, inflate)
    if graph is None:
        found = _dijkstra_counts(grid, goal, connectivity, inflate)
        counts = sorted((row * grid.n_cols + col, n_s, n_d) for (row, col), (n_s, n_d) in found.items())
        return tuple(np.array(column, dtype=np.int64) for column in zip(*counts))
    from scipy.sparse.csgraph import dijkstra

    cells, node_of, matrix = graph
    length = dijkstra(matrix, indices=int(node_of[goal[0] * grid.n_cols + goal[1]]), min_only=True)
    reached = np.isfinite(length)
    if not reached.all():
        length, cells = length[reached], cells[reached]
    scaled = (length * _SCALE).astype(np.int64)  # 2**31 n_s + M n_d, exactly
    n_diagonal = ((scaled & (_SCALE - 1)) * _M_INVERSE) & (_SCALE - 1)
    n_straight = (scaled - n_diagonal * _M) >> _SCALE_BITS
    return cells, n_straight, n_diagonal


def descent_steps(field: np.ndarray, resolution: float, connectivity: int = 8, *,
                  prefer: np.ndarray | None = None, tolerance: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    r"""For every cell, the next cell of a shortest path to the field's goal.

    The next cell of :math:`c` is a neighbour :math:`c'` attaining
    :math:`\min_{c'} \ell(c, c') + D(c')` over :func:`distance_field`'s moves (a
    diagonal only between two finite side cells: a blocked side cell would be cut).
    By the Bellman equation that minimum is :math:`D(c)`, so following the steps
    from any reachable cell walks a shortest path and arrives at the goal after
    :math:`D(c)` metres (up to rounding).

    Shortest paths on a grid are rarely unique (the diagonal and straight moves of an
    8-connected path can come in any order). Ties -- moves within ``tolerance`` [m]
    of the minimum -- go to the neighbour with the largest ``prefer`` value (e.g. the
    clearance of its centre, which keeps a path off the walls while it stays
    shortest), then to the first in :func:`astar`'s move order.

    Parameters
    ----------
    field : ndarray, shape (n_rows, n_cols)
        A :func:`distance_field` (``inf`` where blocked or unreachable).
    resolution : float
        The map's cell size [m] (a straight step's length).
    connectivity : 4 or 8
        The connectivity the field was computed with.
    prefer : ndarray, shape (n_rows, n_cols), optional
        Tie-break score per cell (larger first); None: move order only.
    tolerance : float
        Path-length slack [m] within which two moves tie.

    Returns
    -------
    next_cell : ndarray of intp, shape (n_rows * n_cols,)
        Flat index (``row * n_cols + col``) of the next cell; ``-1`` at the goal and
        at unreachable cells.
    step_length : ndarray of float64, shape (n_rows * n_cols,)
        Length [m] of that step (``0`` where there is none).
    """
    field = np.asarray(field, dtype=float)
    if field.ndim != 2:
        raise ValueError(f"descent_steps: field must be a 2-D array, got shape {field.shape}")
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        raise ValueError(f"descent_steps: connectivity={connectivity!r}; expected 4 or 8")
    n_rows, n_cols = field.shape
    if prefer is None:
        prefer = np.zeros(field.shape)
    prefer = np.asarray(prefer, dtype=float)
    if prefer.shape != field.shape:
        raise ValueError(f"descent_steps: prefer must have the field's shape {field.shape}, "
                         f"got {prefer.shape}")
    padded = np.pad(field, 1, constant_values=math.inf)
    padded_prefer = np.pad(prefer, 1, constant_values=-math.inf)
    finite = np.isfinite(padded)
    moves = _MOVES if connectivity == 8 else _STRAIGHT
    resolution_steps = []  # (d_row, d_col, D(c') + step length, step length, tie-break score)
    rows, cols = np.indices(field.shape)
    h = float(resolution)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"descent_steps: resolution must be a positive cell size in m, got {resolution!r}")
    for d_row, d_col in moves:
        value = padded[1 + d_row:1 + d_row + n_rows, 1 + d_col:1 + d_col + n_cols]
        if d_row and d_col:
            allowed = finite[1 + d_row:1 + d_row + n_rows, 1:1 + n_cols] \
                & finite[1:1 + n_rows, 1 + d_col:1 + d_col + n_cols]
            value = np.where(allowed, value, math.inf)
            length = math.sqrt(2.0) * h
        else:
            length = h
        score = padded_prefer[1 + d_row:1 + d_row + n_rows, 1 + d_col:1 + d_col + n_cols]
        resolution_steps.append((d_row, d_col, value + length, length, score))
    total = np.min(np.stack([t for _, _, t, _, _ in resolution_steps]), axis=0)
    best_score = np.full(field.shape, -math.inf)
    next_cell = np.full(field.shape, -1, dtype=np.intp)
    step_length = np.zeros(field.shape)
    moving = np.isfinite(field) & (field > 0)
    for d_row, d_col, candidate, length, score in resolution_steps:
        ties = moving & np.isfinite(candidate) & (candidate <= total + tolerance) & (score > best_score)
        best_score = np.where(ties, score, best_score)
        next_cell = np.where(ties, (rows + d_row) * n_cols + (cols + d_col), next_cell)
        step_length = np.where(ties, length, step_length)
    return next_cell.ravel(), step_length.ravel()


def field_path(field: np.ndarray, resolution: float, start_cell: Cell, max_length: float = math.inf,
               connectivity: int = 8) -> tuple[list[Cell], float]:
    """Walk a shortest path down ``field`` from ``start_cell`` for up to ``max_length`` [m].

    Follows :func:`descent_steps` until the goal, or until the length walked reaches
    ``max_length`` (the first cell at or beyond it is the last one returned: the
    *look-ahead point* of a path follower). Returns the cells (start included) and
    the length walked [m]; from an unreachable cell, ``([start_cell], inf)``.
    """
    field = np.asarray(field, dtype=float)
    row, col = (int(v) for v in start_cell)
    if not (0 <= row < field.shape[0] and 0 <= col < field.shape[1]):
        raise ValueError(f"field_path: start_cell {(row, col)} is outside the {field.shape} field")
    if not math.isfinite(field[row, col]):
        return [(row, col)], math.inf
    next_cell, step_length = descent_steps(field, resolution, connectivity)
    n_cols = field.shape[1]
    cell, walked, path = row * n_cols + col, 0.0, [(row, col)]
    while next_cell[cell] >= 0 and walked < max_length:
        walked += step_length[cell]
        cell = int(next_cell[cell])
        path.append(divmod(cell, n_cols))
    return path, walked
