r"""Greenhouse: seed S1's skid-steer rover between tomato rows, guided by a local goal.

S1 (an MSc thesis: a Lynxmotion A4WD1 rover in a simulated tomato greenhouse,
DDQN) gives the robot, the sensor, the network and the reward in words, but no
greenhouse dimensions. :func:`greenhouse_map` draws our plan from named
parameters (plant rows, aisles, a headland corridor, walls), bundled as the ROS
map ``grids/greenhouse.pgm`` + ``.yaml``; :class:`Greenhouse` drives the A4WD1
in it (:class:`~rlnav_edu.worlds.nav.NavWorld` with ``robot="skid_steer"``), sees
104 LiDAR beams and S1's goal vector, whose local goal is read from a
:func:`~rlnav_edu.planning.distance_field` to the episode's goal.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from gymnasium import spaces

from rlnav_edu.kinematics import A4WD1
from rlnav_edu.lidar import Lidar
from rlnav_edu.maps import OccupancyMap
from rlnav_edu.planning import blocked_cells
from rlnav_edu.worlds._checks import positive
from rlnav_edu.worlds.local_goal import (
    LocalGoalWorld,
    clearance_table,
    local_goal_table,
    snap_table,
)
from rlnav_edu.worlds.local_goal import shared_map as _shared_map
from rlnav_edu.worlds.nav import ACTION_SETS, NavReward

__all__ = [
    "ACTIONS",
    "EVAL_SEED",
    "N_BEAMS",
    "N_EVAL_PAIRS",
    "Greenhouse",
    "clearance_table",
    "greenhouse_map",
    "held_out_pairs",
    "local_goal_table",
    "snap_table",
]

#: S1's five commands (v [m/s], ω [rad/s]) in action order: forward, forward-left,
#: forward-right, rotate left, rotate right (S1 Fig. 14 has 5 outputs; its text says six).
ACTIONS: tuple[tuple[float, float], ...] = tuple(ACTION_SETS["s1"][:5])
#: LiDAR beams: with 3 goal values and 5 actions, TwoStreamNet's defaults then have
#: S1 Fig. 14's 2,756,453 parameters.
N_BEAMS = 104
#: Seed of the held-out start/goal pairs (training draws never repeat one of them).
EVAL_SEED = 20_250_311
N_EVAL_PAIRS = 100


def greenhouse_map(*, n_rows: int = 4, row_length: float = 5.0, row_width: float = 0.5,
                   aisle_width: float = 0.8, headland: float = 1.5, wall: float = 0.1,
                   resolution: float = 0.05, name: str = "greenhouse") -> OccupancyMap:
    """The greenhouse plan: parallel plant rows, aisles between them, a headland corridor, walls.

    The free interior is ``[0, W] x [0, H]`` m with ``W = headland + row_length`` and
    ``H = (n_rows + 1) aisle_width + n_rows row_width``, walled all round. The plant
    rows run along x from ``x = headland`` to the far wall (each aisle is a dead end
    there), so the only way from one aisle to another is the headland corridor
    ``[0, headland] x [0, H]`` across the near end (S1's "vertical corridor"). Aisle
    ``k`` (from the bottom, ``0 .. n_rows``) spans
    ``y ∈ [k (aisle_width + row_width), k (aisle_width + row_width) + aisle_width]``;
    the outer aisles run along the walls.

    With the defaults (4 rows of 5 m x 0.5 m, 0.8 m aisles, a 1.5 m headland) the
    interior is 6.5 m x 6 m and the A4WD1's footprint (radius 0.171 m) leaves
    0.229 m each side in an aisle: S1's "narrow corridors".

    Parameters
    ----------
    n_rows : int
        Plant rows (there are ``n_rows + 1`` aisles).
    row_length, row_width, aisle_width, headland, wall : float
        Lengths [m]; each must be a whole number of cells.
    resolution : float
        Cell size [m]: every length above is a whole number of cells.
    name : str
        :attr:`OccupancyMap.name <rlnav_edu.maps.OccupancyMap.name>` of the plan.

    Returns
    -------
    OccupancyMap
        Origin ``(-wall, -wall)``, so world coordinates are the interior's;
        ``meta["aisles"]`` lists each aisle's ``(y_low, y_high)`` [m] and
        ``meta["rows_x"]`` the rows' ``(x_start, x_end)`` [m].
    """
    if isinstance(n_rows, bool) or not isinstance(n_rows, int | np.integer) or n_rows < 1:
        raise ValueError(f"greenhouse_map: n_rows must be a positive integer, got {n_rows!r}")
    resolution = positive("greenhouse_map", resolution, "resolution", "m")

    def cells(value: float, label: str) -> int:
        value = positive("greenhouse_map", value, label, "m")
        count = round(value / resolution)
        if abs(count * resolution - value) > 1e-9:
            raise ValueError(
                f"greenhouse_map: {label}={value!r} m is not a whole number of {resolution:g} m cells"
            )
        return count

    n_row, n_length = cells(row_width, "row_width"), cells(row_length, "row_length")
    n_aisle, n_head, n_wall = (
        cells(aisle_width, "aisle_width"),
        cells(headland, "headland"),
        cells(wall, "wall"),
    )
    width_cells = n_head + n_length
    height_cells = (n_rows + 1) * n_aisle + n_rows * n_row
    occupied = np.ones((height_cells + 2 * n_wall, width_cells + 2 * n_wall), dtype=bool)
    occupied[n_wall:-n_wall, n_wall:-n_wall] = False
    aisles = []
    for k in range(n_rows + 1):
        low = k * (n_aisle + n_row)
        aisles.append([round(low * resolution, 9), round((low + n_aisle) * resolution, 9)])
        if k < n_rows:  # the plant row above aisle k; row 0 of the array is the top (y grows up)
            bottom = low + n_aisle
            top_row = n_wall + height_cells - (bottom + n_row)
            occupied[top_row : top_row + n_row, n_wall + n_head : n_wall + width_cells] = True
    meta = {
        "description": f"greenhouse: {n_rows} plant rows of {n_length * resolution:g} m x "
        f"{n_row * resolution:g} m, {n_aisle * resolution:g} m aisles (dead ends at the "
        f"far wall), a {n_head * resolution:g} m headland corridor, walls all round",
        "aisles": aisles,
        "rows_x": [round(n_head * resolution, 9), round(width_cells * resolution, 9)],
    }
    return OccupancyMap(
        occupied,
        resolution=resolution,
        origin=(-n_wall * resolution, -n_wall * resolution),
        name=name,
        meta=meta,
    )


def held_out_pairs(n: int = N_EVAL_PAIRS, seed: int = EVAL_SEED, **world: Any) -> np.ndarray:
    """Fixed start/goal pairs, shape (n, 5): rows ``(x, y, θ, g_x, g_y)`` [m, m, rad, m, m].

    Drawn once from ``seed`` exactly as training episodes draw theirs (goal and start
    anywhere in free space for the footprint, at least ``min_path_distance`` apart by
    path), so the set is the same on every machine. With the defaults this is the
    held-out evaluation set, which training never draws (:meth:`Greenhouse.reset`
    rejects a draw that repeats one of its start/goal cell pairs). Other seeds give
    other fixed sets (the thesis's 30-episode protocol uses one per training seed).
    ``world`` are :class:`Greenhouse` keywords that change the geometry (``map``,
    ``radius``, ``min_path_distance``, ``margin``). Read-only; cached for a bundled map
    named by a string (:func:`functools.lru_cache`), drawn again for a map object.
    """
    if isinstance(world.get("map"), OccupancyMap):
        return _draw_held_out_pairs(int(n), int(seed), world)
    return _held_out_pairs_of_named_map(int(n), int(seed), tuple(sorted(world.items())))


@functools.lru_cache(maxsize=32)
def _held_out_pairs_of_named_map(n: int, seed: int, world: tuple) -> np.ndarray:
    return _draw_held_out_pairs(n, seed, dict(world))


def _draw_held_out_pairs(n: int, seed: int, world: dict[str, Any]) -> np.ndarray:
    env = Greenhouse(**world, eval_pairs=False)
    env.reset(seed=seed)  # seeds the generator; the draws below are the set
    pairs = np.array([[*start, *goal] for start, goal in (env._draw_pair(avoid=False) for _ in range(n))])
    pairs.setflags(write=False)
    return pairs


class Greenhouse(LocalGoalWorld):
    r"""Seed S1's greenhouse: the A4WD1 skid-steer rover drives between plant rows to a goal.

    ## Description
    :class:`~rlnav_edu.worlds.nav.NavWorld` on the bundled ROS map ``greenhouse``
    (:func:`greenhouse_map`: four 5 m plant rows, 0.8 m aisles that end at the far
    wall, a 1.5 m headland corridor): the A4WD1 (S1 section 10) with exact ICR
    skid-steer motion (S1 eqs. 1-9, :func:`~rlnav_edu.kinematics.skid_steer`), its
    footprint disk (radius :attr:`~rlnav_edu.kinematics.WheeledRobot.footprint_radius`
    = 0.171 m) and S1's 360° LiDAR (0.02-12 m, σ = 0.01 m) with 104 beams. Each
    episode's goal has its distance field on the grid inflated by the footprint
    (:func:`~rlnav_edu.planning.distance_field`) and, read from it, each cell's
    *local goal*: the point ``look_ahead`` metres along the shortest collision-free
    path (:meth:`~rlnav_edu.worlds.local_goal.GoalTables.local_goal`, walked the first
    time the rover is in the cell; :func:`local_goal_table` for every cell at once).
    The map keeps the fields of the goals it has seen
    (:func:`~rlnav_edu.worlds.local_goal.goal_tables`), so a goal that comes back
    costs a lookup. The local goal, its reward and ``info`` are
    :class:`~rlnav_edu.worlds.local_goal.LocalGoalWorld`'s.

    ## Action Space
    ``Discrete(5)`` (:data:`ACTIONS`), held for ``dt = 0.5`` s: forward (0.3, 0),
    forward-left (0.3, 0.6), forward-right (0.3, -0.6), rotate left (0, 1),
    rotate right (0, -1) as (v [m/s], ω [rad/s]) commands to the wheels (the skid
    turns slower than commanded, ICR expansion χ = 1.5).

    With ``continuous=True``: the command ``(v [m/s], ω [rad/s])`` itself,
    ``Box([0, -1], [0.3, 1], (2,), float32)`` (the span of the five commands), clipped
    to the box and not scaled (:class:`~rlnav_edu.worlds.nav.NavWorld`'s Action Space),
    sent to the wheels the same way; wrap with gymnasium's ``RescaleAction`` for a
    ``[-1, 1]`` box.

    ## Observation Space
    ``Box(-1, 1, (107,), float32)``: S1 section 11.4.2's goal vector, then the beams,
    so :class:`~rlnav_edu.nn.TwoStreamNet` reads it as is:

    * ``obs[0]``: distance to the goal, capped: :math:`2 \min(d, d_{cap}) / d_{cap} - 1`;
    * ``obs[1]``: distance to the local goal: :math:`2 \min(d_l, L) / L - 1` (``L`` the look-ahead);
    * ``obs[2]``: bearing of the local goal, :math:`e_l / \pi` with
      :math:`e_l = \operatorname{atan2}(l_y - y, l_x - x) - \theta` wrapped to (-π, π];
    * ``obs[3:]``: the 104 ranges scaled linearly to [-1, 1] (readings beyond the
      range read as the maximum, S1's "inf -> max range").

    ## Starting State
    A goal at the centre of a random cell free for the footprint, then a start at
    the centre of a random cell at least ``min_path_distance`` (3 m) from it by path,
    heading uniform (S1 section 11.4.1: "a random position ... the goal is also a
    random point ... in free space"). ``reset(options={"pair": i})`` starts held-out
    pair ``i`` of :attr:`eval_pairs` (:func:`held_out_pairs`), which training never
    draws; ``options={"start": ..., "goal": ...}`` sets either.

    ## Rewards
    S1 section 11.4.2, with one term of ours:

    .. math::
        r_t = \begin{cases}
          r_\text{collision} & \text{collision (terminal)}\\
          r_\text{goal} & \lVert p_t - g\rVert \le \text{tol (terminal)}\\
          -c_\text{heading}\,|e_l| / \pi \;+\; k\,\bigl(D(s_t) - D(s_{t+1})\bigr) & \text{otherwise}
        \end{cases}

    with :math:`D` the distance field [m] at the robot's cell and :math:`k` =
    ``progress`` [1/m] (default 1). The progress term is potential-based shaping
    (Ng, Harada & Russell 1999): along any path it telescopes to
    :math:`k (D(s_0) - D(s_T))`, so a loop earns nothing and the optimal policies
    are those of the unshaped task. Terminal rewards are exact (no shaping on the
    terminal step), so a collision's reward is exactly ``reward.collision`` and
    :class:`~rlnav_edu.replay.CollisionReplay` recognises it.

    ## Episode End
    Termination on a collision (the footprint touches an occupied cell along the
    motion; S1 uses "minimum LiDAR range below a threshold", which a disk test makes
    exact) or at the goal (within ``goal_tolerance`` = 0.25 m); truncation after
    ``max_steps`` (400).

    ``info`` holds NavWorld's keys (``pose``, ``goal``, ``is_success``,
    ``collision``, ``distance``, ``steps``) and ``local_goal`` (x, y) [m],
    ``path_distance`` (the field at the robot, m), ``shortest_path`` (the field at
    the start, m: the ``l`` of SPL) and ``path_length`` (the length driven so far, m).

    ## Arguments
    * ``map``: the bundled ``"greenhouse"`` (default) or any
      :class:`~rlnav_edu.maps.OccupancyMap` (e.g. :func:`greenhouse_map` with other rows).
    * ``look_ahead`` [m]: the local goal's distance along the path (default 1.0).
    * ``goal_distance_cap`` [m]: cap of the goal distance input (default 5.0, S1:
      "capped at a maximum value to focus the Q-values on the local neighborhood").
    * ``min_path_distance`` [m]: shortest start-goal path of a random draw (default 3).
    * ``progress`` [1/m]: the shaping coefficient ``k`` (0 turns it off).
    * ``eval_pairs``: compute the held-out set eagerly (False: on first use).
    * ``continuous``: ``Box`` (v, ω) actions (see Action Space); the same held-out pairs.
    * ``start`` ``(x, y, θ)``, ``goal`` ``(x, y)``: fixed instead of drawn (a fixed goal
      keeps its distance field from one episode to the next).
    * NavWorld's ``dt``, ``radius``, ``lidar``, ``goal_tolerance``, ``max_steps``,
      ``reward`` (a :class:`~rlnav_edu.worlds.nav.NavReward`: ``goal``, ``collision``,
      ``heading`` (of the local goal's bearing), ``step`` and the clearance penalty, off by
      default), ``render_mode``.

    ## References
    * Seed S1 (MSc thesis): the A4WD1, the LiDAR, the goal vector and reward of
      section 11.4.2, random start and goal (11.4.1), the network of Fig. 14.
    * A. Ng, D. Harada, S. Russell (1999), Policy invariance under reward
      transformations, ICML.
    * P. Anderson et al. (2018), On evaluation of embodied navigation agents (SPL).

    ## Version History
    * v0: initial version.
    """

    def __init__(
        self,
        map: OccupancyMap | str = "greenhouse",
        *,
        look_ahead: float = 0.6,
        goal_distance_cap: float = 5.0,
        min_path_distance: float = 3.0,
        progress: float = 1.0,
        margin: float = 0.1,
        observe_range: float | None = 3.0,
        eval_pairs: bool = True,
        dt: float = 0.5,
        radius: float | None = None,
        lidar: Lidar | None = None,
        goal_tolerance: float = 0.25,
        max_steps: int = 400,
        reward: NavReward | dict | None = None,
        render_mode: str | None = None,
        start=None,
        goal=None,
        continuous: bool = False,
    ) -> None:
        radius = A4WD1.footprint_radius if radius is None else radius
        lidar = Lidar.s1(n_beams=N_BEAMS) if lidar is None else lidar
        super().__init__(
            _shared_map(map),
            look_ahead=look_ahead,
            margin=margin,
            progress=progress,
            robot="skid_steer",
            actions=ACTIONS,
            dt=dt,
            radius=radius,
            lidar=lidar,
            goal_tolerance=goal_tolerance,
            min_goal_distance=0.0,
            max_steps=max_steps,
            reward=reward,
            render_mode=render_mode,
            start=start,
            goal=goal,
            continuous=continuous,
        )
        self.goal_distance_cap = positive("Greenhouse", goal_distance_cap, "goal_distance_cap", "m")
        self.min_path_distance = float(min_path_distance)
        if not math.isfinite(self.min_path_distance) or self.min_path_distance < 0:
            raise ValueError(f"Greenhouse: min_path_distance must be >= 0 m, got {min_path_distance!r}")
        self._world = {
            "map": map if isinstance(map, str) else self.map,
            "radius": self.radius,
            "min_path_distance": self.min_path_distance,
            "margin": self.margin,
        }
        if observe_range is None:
            observe_range = self.lidar.max_range
        observe_range = positive("Greenhouse", observe_range, "observe_range", "m")
        if not self.lidar.min_range < observe_range <= self.lidar.max_range:
            raise ValueError(f"Greenhouse: observe_range must lie in ({self.lidar.min_range}, "
                             f"{self.lidar.max_range}] m (the sensor's range), got {observe_range!r}")
        self.observe_range = observe_range
        self._range_scale = 2.0 / (observe_range - self.lidar.min_range)
        self._range_offset = -1.0 - self.lidar.min_range * self._range_scale
        n_beams = self.lidar.n_beams
        self.observation_space = spaces.Box(-1.0, 1.0, (n_beams + 3,), dtype=np.float32)
        free_cells = np.flatnonzero(~blocked_cells(self.map, self.plan_radius).ravel())
        if free_cells.size == 0:
            raise ValueError(
                f"Greenhouse: no cell of map {self.map.name!r} is free for a footprint "
                f"of radius {self.radius} m with a margin of {self.margin} m"
            )
        self._free_cells = free_cells
        self._eval_pairs = None
        self._eval_cells: set[tuple[int, int]] = set()
        if eval_pairs:
            self._load_eval_pairs()

    # ------------------------------------------------------------ held-out pairs
    def _load_eval_pairs(self) -> None:
        self._eval_pairs = held_out_pairs(N_EVAL_PAIRS, EVAL_SEED, **self._world)
        self._eval_cells = {self._pair_cells(row) for row in self._eval_pairs}

    def _pair_cells(self, row) -> tuple[int, int]:
        start = self.map.world_to_cell(row[0], row[1])
        goal = self.map.world_to_cell(row[3], row[4])
        n_cols = self.map.n_cols
        return int(start[0]) * n_cols + int(start[1]), int(goal[0]) * n_cols + int(goal[1])

    @property
    def eval_pairs(self) -> np.ndarray:
        """The held-out start/goal pairs, shape (100, 5): ``(x, y, θ, g_x, g_y)``."""
        if self._eval_pairs is None:
            self._load_eval_pairs()
        return self._eval_pairs

    # ------------------------------------------------------------ sampling
    def _start_cells(self) -> np.ndarray:
        """Flat indices of the cells at least ``min_path_distance`` from this episode's goal by path."""
        return self._tables.cells_at_least(self.min_path_distance)

    def _pose_at(self, cell: int, heading: float) -> np.ndarray:
        x, y = self.map.cell_to_world(*divmod(cell, self.map.n_cols))
        return np.array([x, y, heading])

    def _draw_pair(self, avoid: bool = True):
        """A goal cell centre, then a start cell centre >= min_path_distance away by path (cell indices
        drawn from ``self.np_random``); with ``avoid``, never a held-out pair's cells."""
        rng = self.np_random
        for _ in range(1000):
            goal_cell = int(self._free_cells[rng.integers(self._free_cells.size)])
            goal = np.array(self.map.cell_to_world(*divmod(goal_cell, self.map.n_cols)), dtype=float)
            self._use_goal(goal)
            candidates = self._start_cells()
            if candidates.size == 0:
                continue
            start_cell = int(candidates[rng.integers(candidates.size)])
            heading = float(rng.uniform(-math.pi, math.pi))
            if avoid and (start_cell, goal_cell) in self._eval_cells:
                continue
            return self._pose_at(start_cell, heading), goal
        raise ValueError(
            f"Greenhouse: could not draw a start {self.min_path_distance} m or more from a goal "
            f"by path on map {self.map.name!r}; lower min_path_distance"
        )

    # ------------------------------------------------------------ placing the robot
    def draw_start_goal(self, options: dict) -> tuple[np.ndarray, np.ndarray]:
        """The start and goal of :meth:`reset` (see Starting State): a held-out pair
        (``options["pair"]``), the given or fixed ones, or a random pair (:meth:`_draw_pair`)."""
        if options.get("pair") is not None:
            pairs = self.eval_pairs
            index = options.pop("pair")
            if (
                isinstance(index, bool)
                or not isinstance(index, int | np.integer)
                or not 0 <= index < len(pairs)
            ):
                raise ValueError(
                    f"Greenhouse: options['pair'] must be an integer in [0, {len(pairs)}), got {index!r}"
                )
            options["start"], options["goal"] = pairs[int(index)][:3], pairs[int(index)][3:]
        start = options.get("start", self.start)
        goal = options.get("goal", self.goal)
        if start is None and goal is None:
            start, goal = self._draw_pair()
        elif goal is None:
            raise ValueError("Greenhouse: a start needs a goal (options={'start': ..., 'goal': ...})")
        else:
            goal = self._checked_goal(goal)
            self._use_goal(goal)
            if start is None:
                candidates = self._start_cells()
                if candidates.size == 0:
                    raise ValueError(
                        f"Greenhouse: no start lies {self.min_path_distance} m or more from goal "
                        f"{tuple(goal)} by path"
                    )
                cell = int(candidates[self.np_random.integers(candidates.size)])
                start = self._pose_at(cell, float(self.np_random.uniform(-math.pi, math.pi)))
        return super().draw_start_goal({"start": start, "goal": goal})

    # ------------------------------------------------------------ pieces
    def _observation(self, distance: float, error: float) -> np.ndarray:
        """S1's goal vector (goal distance, local-goal distance, local-goal bearing), then the beams
        (``error``, NavWorld's bearing of the final goal, is not used)."""
        obs = np.empty(self.ranges.shape[0] + 3, dtype=np.float32)
        obs[0] = 2.0 * min(distance, self.goal_distance_cap) / self.goal_distance_cap - 1.0
        obs[1] = 2.0 * min(self._local_distance, self.look_ahead) / self.look_ahead - 1.0
        obs[2] = self._bearing / math.pi
        obs[3:] = self._beams()
        return obs

    def beam_features(self, ranges: np.ndarray) -> np.ndarray:
        """Ranges [m] capped at ``observe_range``, scaled to [-1, 1] (one scan or a batch)."""
        scaled = np.minimum(ranges, self.observe_range)
        scaled *= self._range_scale
        scaled += self._range_offset
        np.minimum(scaled, 1.0, out=scaled)  # = np.clip(scaled, -1, 1), which costs more
        np.maximum(scaled, -1.0, out=scaled)
        return scaled
