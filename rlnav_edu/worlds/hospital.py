r"""HospitalLobby: seed S0's telepresence robot from the main entrance A to the ward B.

S0 drives a telepresence robot (0.43 m wide) through a hospital lobby with 8 static
4 x 4 ft obstacles on a curved route of about 10.5 m, and gives no map.
:func:`hospital_map` draws our lobby from named parameters (walls, the entrance A, a
reception desk, the ward wing with its corridor, the 8 obstacles), bundled as the ROS
map ``grids/hospital_lobby.pgm`` + ``.yaml``. :class:`HospitalLobby` drives S0's robot
there (:class:`~rlnav_edu.worlds.nav.NavWorld`, exact differential-drive arcs, S0's
eight commands) with Nav-v0's observation followed by a *local goal* read from a
:func:`~rlnav_edu.planning.distance_field` to B (the device of
:mod:`rlnav_edu.worlds.greenhouse`, tables from :mod:`rlnav_edu.worlds.local_goal`).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from gymnasium import spaces

from rlnav_edu.lidar import Lidar
from rlnav_edu.maps import OccupancyMap
from rlnav_edu.planning import blocked_cells
from rlnav_edu.worlds._checks import positive
from rlnav_edu.worlds.local_goal import LocalGoalWorld, shared_map
from rlnav_edu.worlds.nav import ACTION_SETS, NavReward

__all__ = [
    "ACTIONS",
    "EVAL_SEED",
    "GOAL",
    "N_EVAL_TRIPS",
    "OBSTACLE_CORNERS",
    "RADIUS",
    "START_REGION",
    "VERIFICATION_STARTS",
    "HospitalLobby",
    "held_out_trips",
    "hospital_map",
]

#: S0 eq. 8's eight commands (v [m/s], ω [rad/s]) in its order: front, back, left, right,
#: left-front, right-front, left-rear, right-rear (:data:`~rlnav_edu.worlds.nav.ACTION_SETS` ``"s0"``).
ACTIONS: tuple[tuple[float, float], ...] = ACTION_SETS["s0"]
#: Footprint radius [m]: S0's robot is 0.43 m wide (radius 0.215 m), rounded up.
RADIUS = 0.23
#: The ward B [m]: 1.2 m inside the ward corridor's mouth, on its centre line.
GOAL = (10.8, 6.6)
#: The start region around the entrance A, ``(x_low, x_high, y_low, y_high)`` [m]: a
#: 1.5 m x 1.5 m box inside the entrance doors.
START_REGION = (2.55, 4.05, 0.45, 1.95)
#: Lower-left corners [m] of the 8 square obstacles of 1.22 m (4 ft).
OBSTACLE_CORNERS = ((4.4, 1.6), (6.8, 1.0), (8.0, 3.0), (3.0, 3.6),
                    (5.6, 3.4), (6.8, 5.4), (1.6, 6.0), (4.2, 5.8))
#: S0 Table 4's 4 verification trips: fixed start poses ``(x [m], y [m], θ [rad])`` in region A
#: (S0 gives none; ours: the region's centre facing into the lobby and three corners).
VERIFICATION_STARTS: tuple[tuple[float, float, float], ...] = (
    (3.3, 1.2, math.pi / 2),
    (2.75, 0.75, 0.0),
    (3.85, 1.75, math.pi / 4),
    (2.75, 1.75, math.pi),
)
#: Seed and size of the held-out random trips (training never starts from one of their cells).
EVAL_SEED = 20_250_412
N_EVAL_TRIPS = 50


def hospital_map(
    *,
    width: float = 12.0,
    height: float = 8.0,
    wall: float = 0.1,
    entrance: tuple[float, float] = (2.5, 4.1),
    desk: tuple[float, float, float, float] = (0.0, 1.6, 0.6, 2.0),
    ward_x: float = 9.6,
    corridor: tuple[float, float] = (5.9, 1.4),
    obstacles: tuple[tuple[float, float], ...] = OBSTACLE_CORNERS,
    obstacle_size: float = 1.22,
    resolution: float = 0.05,
    name: str = "hospital_lobby",
) -> OccupancyMap:
    """The lobby plan: walls, entrance A, reception desk, ward wing with its corridor, 8 obstacles.

    The free interior is ``[0, width] x [0, height]`` m (12 m x 8 m, the issue's probe),
    walled all round (``wall`` thick, outside it). All coordinates are world metres, x
    right, y up, origin at the interior's lower-left corner:

    * ``entrance = (x_low, x_high)``: the main entrance doors in the bottom wall (A), 1.6 m
      wide; the doors are closed behind the robot (the wall is drawn solid), the start
      region :data:`START_REGION` lies inside them.
    * ``desk = (x, y, w, h)``: the reception desk, a 0.6 m x 2.0 m counter against the left
      wall facing the entrance.
    * ``ward_x`` and ``corridor = (y_low, width)``: the ward wing fills ``x >= ward_x``
      (solid: rooms the robot does not enter) except the ward corridor
      ``[ward_x, width] x [y_low, y_low + width]`` (1.4 m wide, 2.4 m deep, a dead end at
      the far wall), whose mouth opens on the lobby at ``x = ward_x``; B (:data:`GOAL`)
      lies on its centre line 1 m inside the mouth.
    * ``obstacles``: lower-left corners of the squares of side ``obstacle_size`` (S0's
      4 ft = 1.22 m). A square is rasterised conservatively: every cell it overlaps is
      occupied, so on 0.05 m cells each is 25 cells = 1.25 m (corners must lie on cell
      boundaries).

    With the defaults the obstacles stand in staggered rows between A and the corridor
    mouth, 1.1 m or more apart along the route (every gap the route uses is at least
    0.9 m clear), and the shortest route A→B curves: east along the entrance hall,
    north-east through the gap between the first two obstacles, then north-east past the
    third and into the corridor. Its length on the grid inflated by the footprint
    (0.23 m) plus the 0.1 m planning margin, from the start region's centre (3.3, 1.2) to
    B, is **10.57 m** (:func:`~rlnav_edu.planning.distance_field`, 8-connected; S0's text:
    "about 10.5 m"), the straight line 9.24 m; the 50 held-out trips' range from 10.06 m
    to 11.47 m (mean 10.69 m). A route 0.9 m wide all along (the grid inflated by 0.45 m)
    exists and is 11.18 m long.

    Parameters
    ----------
    width, height, wall : float
        Interior size and wall thickness [m]; whole numbers of cells.
    entrance : (float, float)
        The doors' span along the bottom wall [m] (recorded in ``meta``; the wall stays solid).
    desk : (x, y, w, h)
        The reception desk's lower-left corner and size [m].
    ward_x : float
        x [m] of the ward wing's wall (the corridor's mouth).
    corridor : (y_low, width)
        The ward corridor's lower edge and width [m].
    obstacles : sequence of (x, y)
        Lower-left corners [m] of the square obstacles.
    obstacle_size : float
        Their side [m].
    resolution : float
        Cell size [m].
    name : str
        The map's name.

    Returns
    -------
    OccupancyMap
        Origin ``(-wall, -wall)``; ``meta`` records ``entrance``, ``desk``, ``ward_x``,
        ``corridor``, ``obstacles`` and ``obstacle_size`` as drawn.
    """
    resolution = positive("hospital_map", resolution, "resolution", "m")

    def on_grid(value: float, label: str) -> int:
        count = round(float(value) / resolution)
        if not math.isfinite(float(value)) or abs(count * resolution - float(value)) > 1e-9:
            raise ValueError(
                f"hospital_map: {label}={value!r} m is not a whole number of {resolution:g} m cells"
            )
        return count

    n_width = on_grid(positive("hospital_map", width, "width", "m"), "width")
    n_height = on_grid(positive("hospital_map", height, "height", "m"), "height")
    n_wall = on_grid(positive("hospital_map", wall, "wall", "m"), "wall")
    side = positive("hospital_map", obstacle_size, "obstacle_size", "m")
    occupied = np.ones((n_height + 2 * n_wall, n_width + 2 * n_wall), dtype=bool)
    occupied[n_wall:-n_wall, n_wall:-n_wall] = False

    def fill(x0: float, y0: float, x1: float, y1: float, label: str) -> None:
        """Occupy every interior cell the rectangle [x0, x1] x [y0, y1] overlaps."""
        if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
            raise ValueError(f"hospital_map: {label} [{x0}, {x1}] x [{y0}, {y1}] m must lie inside "
                             f"the {width} m x {height} m interior")
        c0, c1 = math.floor(x0 / resolution + 1e-9), math.ceil(x1 / resolution - 1e-9)
        r0, r1 = math.floor(y0 / resolution + 1e-9), math.ceil(y1 / resolution - 1e-9)
        top = n_wall + n_height  # array row of y = 0 (row 0 is the top, y grows up)
        occupied[top - r1 : top - r0, n_wall + c0 : n_wall + c1] = True

    dx, dy, dw, dh = (float(v) for v in desk)
    fill(dx, dy, dx + dw, dy + dh, "desk")
    y_low, corridor_width = (float(v) for v in corridor)
    on_grid(ward_x, "ward_x")
    on_grid(y_low, "corridor y_low")
    on_grid(corridor_width, "corridor width")
    fill(ward_x, 0.0, width, y_low, "ward wing below the corridor")
    fill(ward_x, y_low + corridor_width, width, height, "ward wing above the corridor")
    corners = []
    for k, corner in enumerate(obstacles):
        x0, y0 = (float(v) for v in corner)
        on_grid(x0, f"obstacles[{k}] x")
        on_grid(y0, f"obstacles[{k}] y")
        fill(x0, y0, x0 + side, y0 + side, f"obstacles[{k}]")
        corners.append([x0, y0])
    meta = {
        "description": f"hospital lobby: {width:g} m x {height:g} m, entrance A in the bottom wall, "
        f"a reception desk, the ward corridor mouth at x = {ward_x:g} m, {len(corners)} square "
        f"obstacles of {side:g} m",
        "entrance": [float(v) for v in entrance],
        "desk": [dx, dy, dw, dh],
        "ward_x": float(ward_x),
        "corridor": [y_low, corridor_width],
        "obstacles": corners,
        "obstacle_size": side,
    }
    return OccupancyMap(occupied, resolution=resolution, origin=(-n_wall * resolution, -n_wall * resolution),
                        name=name, meta=meta)


# ------------------------------------------------------------------ starts
def _region_cells(grid_map: OccupancyMap, plan_radius: float, region) -> np.ndarray:
    """Flat indices of the cells whose centre lies in ``region`` and that the inflated grid leaves free."""
    x_low, x_high, y_low, y_high = (float(v) for v in region)
    rows, cols = np.indices(grid_map.shape)
    x, y = grid_map.cell_to_world(rows, cols)
    inside = (x >= x_low) & (x <= x_high) & (y >= y_low) & (y <= y_high)
    cells = np.flatnonzero((inside & ~blocked_cells(grid_map, plan_radius)).ravel())
    if cells.size == 0:
        raise ValueError(f"HospitalLobby: no cell of the start region {tuple(region)} is free for the "
                         f"footprint with its margin ({plan_radius} m) on map {grid_map.name!r}")
    return cells


def held_out_trips(n: int = N_EVAL_TRIPS, seed: int = EVAL_SEED, *,
                   map: OccupancyMap | str = "hospital_lobby",
                   radius: float = RADIUS, margin: float = 0.1,
                   region=START_REGION) -> np.ndarray:
    """Fixed random start poses from region A, shape (n, 3): rows ``(x, y, θ)`` [m, m, rad].

    ``n`` distinct cells of the start region (cell centres, drawn without replacement
    from ``numpy.random.default_rng(seed)``), each with a heading uniform in (-π, π]
    from the same generator, so the set is the same on every machine. Training never
    starts from one of these cells (:meth:`HospitalLobby.reset`). Read-only; cached for a
    bundled map named by a string (:func:`functools.lru_cache`), drawn again for a map object.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"held_out_trips: n must be a positive integer, got {n!r}")
    geometry = (int(n), int(seed), float(radius), float(margin), tuple(region))
    if isinstance(map, OccupancyMap):
        return _draw_held_out_trips(map, *geometry)
    return _held_out_trips_of_named_map(str(map), *geometry)


@functools.lru_cache(maxsize=32)
def _held_out_trips_of_named_map(map_name: str, *geometry) -> np.ndarray:
    return _draw_held_out_trips(map_name, *geometry)


def _draw_held_out_trips(map: OccupancyMap | str, n: int, seed: int, radius: float, margin: float,
                         region: tuple) -> np.ndarray:
    grid_map = shared_map(map)
    cells = _region_cells(grid_map, radius + margin, region)
    if n > cells.size:
        raise ValueError(f"held_out_trips: n={n} exceeds the {cells.size} start cells of region A")
    rng = np.random.default_rng(seed)
    chosen = rng.choice(cells, size=n, replace=False)
    headings = rng.uniform(-math.pi, math.pi, size=n)
    x, y = grid_map.cell_to_world(*np.divmod(chosen, grid_map.n_cols))
    trips = np.stack([x, y, headings], axis=1)
    trips.setflags(write=False)
    return trips


class HospitalLobby(LocalGoalWorld):
    r"""Seed S0's lobby: a telepresence robot drives from the entrance A to the ward B.

    ## Description
    :class:`~rlnav_edu.worlds.nav.NavWorld` on the bundled ROS map ``hospital_lobby``
    (:func:`hospital_map`: a 12 m x 8 m lobby, a reception desk, 8 square obstacles of
    1.22 m, the ward corridor), S0's robot as a disk of radius 0.23 m (0.43 m wide) with
    exact differential-drive arcs, a 24-beam 360° LiDAR of 0.12-3.5 m
    (:meth:`~rlnav_edu.lidar.Lidar.turtlebot3`, as Nav-v0) and a fixed goal B
    (:data:`GOAL`) at the ward. The distance field :math:`D` to B on the grid inflated by
    the footprint and a ``margin`` (:func:`~rlnav_edu.planning.distance_field`) and every
    cell's *local goal* (the point ``look_ahead`` metres down it,
    :meth:`~rlnav_edu.worlds.local_goal.GoalTables.local_goal`, walked when the robot first enters
    the cell) are kept on the map per goal; the local goal, its reward and ``info`` are
    :class:`~rlnav_edu.worlds.local_goal.LocalGoalWorld`'s.

    ## Action Space
    ``Discrete(8)`` in S0 eq. 8's order (:data:`ACTIONS`), held for ``dt = 0.25`` s: front
    (0.2, 0), back (-0.2, 0), left (0, 0.8), right (0, -0.8), left-front (0.2, 0.8),
    right-front (0.2, -0.8), left-rear (-0.2, 0.8), right-rear (-0.2, -0.8) [m/s, rad/s].

    ## Observation Space
    ``Box(-1, 1, (30,), float32)``: Nav-v0's 27 entries, then the local goal's 3:

    * ``obs[:24]``: the ranges scaled linearly, :math:`2 (\ell - 0.12) / (3.5 - 0.12) - 1`;
    * ``obs[24]``: the goal distance capped at the map's diagonal :math:`D_c`,
      :math:`2 \min(d, D_c) / D_c - 1`;
    * ``obs[25:27]``: :math:`\sin e, \cos e` of the heading error to B,
      :math:`e = \operatorname{atan2}(g_y - y, g_x - x) - \theta` wrapped to (-π, π];
    * ``obs[27]``: the local goal's distance, :math:`2 \min(d_l, L) / L - 1` (``L`` the look-ahead);
    * ``obs[28:30]``: :math:`\sin e_l, \cos e_l` of its bearing
      :math:`e_l = \operatorname{atan2}(l_y - y, l_x - x) - \theta`.

    ## Starting State
    Training: the centre of a random cell of the start region :data:`START_REGION` (a
    1.5 m x 1.5 m box inside the entrance, cells free for the inflated footprint) that is
    not a held-out trip's cell, heading uniform in (-π, π]. ``reset(options={"trip": i})``
    starts held-out trip ``i`` (:func:`held_out_trips`, 50 fixed poses),
    ``options={"verification": j}`` S0 Table 4's verification trip ``j``
    (:data:`VERIFICATION_STARTS`, 4 fixed poses), ``options={"start": (x, y, θ)}`` any pose.

    ## Rewards
    As :class:`~rlnav_edu.worlds.greenhouse.Greenhouse`:

    .. math::
        r_t = \begin{cases}
          r_\text{collision} = -10 & \text{collision (terminal)}\\
          r_\text{goal} = +10 & \lVert p_t - g\rVert \le 0.3\ \text{m (terminal)}\\
          -c\,|e_l| / \pi \;+\; k\,\bigl(D(s_t) - D(s_{t+1})\bigr) & \text{otherwise}
        \end{cases}

    with :math:`c = 0.01` (``reward.heading``) and :math:`k` = ``progress`` [1/m]
    (default 1). The progress term is potential-based shaping (Ng, Harada & Russell
    1999): it telescopes to :math:`k (D(s_0) - D(s_T))` along any path, so loops earn
    nothing and the optimal policies are the unshaped task's. Terminal rewards are exact.

    ## Episode End
    Termination on a collision (the footprint swept along the motion touches an occupied
    cell) or at B (within ``goal_tolerance`` = 0.3 m). Truncation after ``max_steps`` = 600
    steps (150 s): the shortest trip (10.5 m at 0.2 m/s) takes at least 210 steps.

    ``info`` holds NavWorld's keys (``pose``, ``goal``, ``is_success``, ``collision``,
    ``distance``, ``steps``) and ``local_goal`` (x, y) [m], ``path_distance`` (D at the
    robot, m), ``shortest_path`` (D at the start, m), ``path_length`` (driven so far, m)
    and ``time_s`` (steps x dt, s).

    ## Arguments
    * ``map``: the bundled ``"hospital_lobby"`` (default) or an
      :class:`~rlnav_edu.maps.OccupancyMap` (e.g. :func:`hospital_map` with other parameters).
    * ``goal`` ``(x, y)``: B (default :data:`GOAL`); ``start_region``: region A.
    * ``look_ahead`` [m] (default 0.6: a scripted local-goal follower -- turn towards it,
      else front -- reaches B on 50/50 held-out trips with 0.6 m, 23/50 with 0.8 m and 3/50
      with 1.0 m, whose straight line to the local goal cuts the obstacles' corners),
      ``margin`` [m] (planner inflation beyond the footprint, default 0.1), ``progress``
      [1/m] (``k``, 0 turns it off).
    * ``held_out``: reserve the held-out trips' cells (default True).
    * NavWorld's ``dt``, ``radius``, ``lidar``, ``goal_tolerance``, ``max_steps``,
      ``reward`` (a :class:`~rlnav_edu.worlds.nav.NavReward`: ``goal``, ``collision``,
      ``heading`` (of the local goal's bearing), ``step`` and the clearance penalty, off by
      default), ``render_mode``.

    ## References
    * Seed S0: the lobby (A, B, 8 obstacles of 4 x 4 ft, a ~10.5 m route), eq. 8's
      actions, Table 4's 4 verification trips.
    * Seed S1 and :mod:`rlnav_edu.worlds.greenhouse`: the local goal on the distance field.
    * A. Ng, D. Harada, S. Russell (1999), Policy invariance under reward transformations, ICML.

    ## Version History
    * v0: initial version.
    """

    def __init__(
        self,
        map: OccupancyMap | str = "hospital_lobby",
        *,
        goal=GOAL,
        start_region=START_REGION,
        look_ahead: float = 0.6,
        margin: float = 0.1,
        progress: float = 1.0,
        held_out: bool = True,
        dt: float = 0.25,
        radius: float = RADIUS,
        lidar: Lidar | None = None,
        goal_tolerance: float = 0.3,
        max_steps: int = 600,
        reward: NavReward | dict | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(shared_map(map), look_ahead=look_ahead, margin=margin, progress=progress,
                         robot="diff_drive", actions=ACTIONS, dt=dt, radius=radius,
                         lidar=Lidar.turtlebot3() if lidar is None else lidar, goal=goal,
                         goal_tolerance=goal_tolerance, min_goal_distance=0.0, max_steps=max_steps,
                         reward=reward, render_mode=render_mode)
        region = tuple(float(v) for v in np.asarray(start_region, dtype=float).reshape(-1))
        if len(region) != 4 or not (region[0] < region[1] and region[2] < region[3]):
            raise ValueError(f"HospitalLobby: start_region must be (x_low, x_high, y_low, y_high) [m] "
                             f"with low < high, got {start_region!r}")
        self.start_region = region
        self._region = _region_cells(self.map, self.plan_radius, region)
        self.observation_space = spaces.Box(-1.0, 1.0, (self.lidar.n_beams + 6,), dtype=np.float32)
        self._use_goal(self.goal)
        self.shortest_route = self._field_at(*self._region_centre())
        self._held_out = held_out
        self._trips: np.ndarray | None = None
        self._trip_cells: set[int] = set()
        if held_out:
            self._trip_cells = {self._cell_index(x, y) for x, y, _ in self.held_out_trips}
        self._training_cells = np.array([c for c in self._region.tolist() if c not in self._trip_cells],
                                        dtype=np.intp)
        self.local_goal = self.goal.copy()

    def _region_centre(self) -> tuple[float, float]:
        x_low, x_high, y_low, y_high = self.start_region
        return 0.5 * (x_low + x_high), 0.5 * (y_low + y_high)

    @property
    def held_out_trips(self) -> np.ndarray:
        """The 50 held-out start poses (:func:`held_out_trips` for this geometry), shape (50, 3)."""
        if self._trips is None:
            world = {"map": self.map, "radius": self.radius, "margin": self.margin,
                     "region": self.start_region}
            if self.map is shared_map("hospital_lobby"):
                world["map"] = "hospital_lobby"
            self._trips = held_out_trips(N_EVAL_TRIPS, EVAL_SEED, **world)
        return self._trips

    # ------------------------------------------------------------ placing the robot
    def draw_start_goal(self, options: dict) -> tuple[np.ndarray, np.ndarray]:
        """The start of :meth:`reset` (see Starting State: a held-out trip, a verification trip, a given
        pose or a random training cell of region A) and the fixed goal B."""
        if options.get("goal") is not None:
            raise ValueError("HospitalLobby: the goal is B, fixed per env (HospitalLobby(goal=...)); "
                             "options['goal'] is not accepted")
        chosen = [name for name in ("trip", "verification", "start") if options.get(name) is not None]
        if len(chosen) > 1:
            raise ValueError(f"HospitalLobby: give one of options 'trip', 'verification', 'start', "
                             f"got {chosen}")
        if options.get("trip") is not None:
            start = self.held_out_trips[self._index(options["trip"], len(self.held_out_trips), "trip")]
        elif options.get("verification") is not None:
            start = VERIFICATION_STARTS[self._index(options["verification"], len(VERIFICATION_STARTS),
                                                    "verification")]
        elif options.get("start") is not None:
            start = options["start"]
        else:
            cells = self._training_cells
            cell = int(cells[self.np_random.integers(cells.size)])
            x, y = self.map.cell_to_world(*divmod(cell, self.map.n_cols))
            start = (float(x), float(y), float(self.np_random.uniform(-math.pi, math.pi)))
        return super().draw_start_goal({"start": start})

    @staticmethod
    def _index(value, n: int, name: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= value < n:
            raise ValueError(f"HospitalLobby: options[{name!r}] must be an integer in [0, {n}), "
                             f"got {value!r}")
        return int(value)

    # ------------------------------------------------------------ pieces
    def _observation(self, distance: float, error: float) -> np.ndarray:
        """Nav-v0's observation (beams, capped goal distance, sin/cos of ``error``), then the local goal's
        capped distance and sin/cos of its bearing."""
        n = self.ranges.shape[0]
        obs = np.empty(n + 6, dtype=np.float32)
        obs[: n + 3] = super()._observation(distance, error)
        obs[n + 3] = 2.0 * min(self._local_distance, self.look_ahead) / self.look_ahead - 1.0
        obs[n + 4] = math.sin(self._bearing)
        obs[n + 5] = math.cos(self._bearing)
        return obs

    def _extra_info(self) -> dict[str, Any]:
        info = super()._extra_info()
        info["time_s"] = self.steps * self.dt
        return info
