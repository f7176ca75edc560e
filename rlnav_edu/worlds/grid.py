"""GridWorld: a discrete gymnasium environment built from an :class:`~rlnav_edu.maps.OccupancyMap`.

The cliff (Sutton & Barto 2018, Example 6.6), the windy gridworld (Example 6.5),
the four rooms (Sutton, Precup & Singh 1999) and gymnasium's FrozenLake are all
this one class with different maps and options (see :mod:`rlnav_edu.worlds.presets`).

The environment exposes its exact model ``P[s][a] = [(prob, next_state, reward,
terminated), ...]`` in the layout of gymnasium's toy_text environments, so
:mod:`rlnav_edu.planning` can compute the ground truth every learner is tested
against.
"""

from __future__ import annotations

import math
import os
from io import StringIO
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlnav_edu.maps import OccupancyMap, load_map

__all__ = [
    "ACTION_NAMES",
    "DEFAULT_REWARDS",
    "MOVES",
    "SLIP_MODELS",
    "GridWorld",
    "perpendicular_moves",
]

#: (d_row, d_col) of each action; rows grow downwards, so "up" is d_row = -1.
#: Actions 0-3 are gymnasium's CliffWalking order; 4-7 are the diagonals of ``moves=8``.
MOVES: tuple[tuple[int, int], ...] = (
    (-1, 0),   # 0 up
    (0, 1),    # 1 right
    (1, 0),    # 2 down
    (0, -1),   # 3 left
    (-1, 1),   # 4 up-right
    (1, 1),    # 5 down-right
    (1, -1),   # 6 down-left
    (-1, -1),  # 7 up-left
)
ACTION_NAMES = ("up", "right", "down", "left", "up-right", "down-right", "down-left", "up-left")
DEFAULT_REWARDS = {"step": -1.0, "goal": -1.0, "hazard": -100.0}
SLIP_MODELS = ("uniform", "perpendicular")

# Colours of the rgb_array rendering.
_RGB = {
    "free": (245, 245, 245),
    "occupied": (45, 45, 55),
    "hazard": (200, 60, 50),
    "start": (150, 190, 230),
    "goal": (70, 170, 80),
    "agent": (30, 80, 200),
}


def perpendicular_moves(action: int) -> tuple[int, int]:
    """The two moves at ±90° to ``action`` (for the ``"perpendicular"`` slip model).

    For 0-3 these are ``(action - 1) % 4`` and ``(action + 1) % 4``, exactly
    gymnasium's FrozenLake; for a diagonal they are the two other diagonals at
    ±90° (up-right -> up-left, down-right).
    """
    d_row, d_col = MOVES[action]
    left = (-d_col, d_row)
    right = (d_col, -d_row)
    return MOVES.index(left), MOVES.index(right)


def _slip_distribution(action: int, n_actions: int, slip: float, model: str) -> list[tuple[int, float]]:
    """``[(move, probability), ...]`` actually executed when ``action`` is chosen."""
    if slip == 0.0:
        return [(action, 1.0)]
    if model == "uniform":
        others = [b for b in range(n_actions) if b != action]
        share = slip / len(others)
        return [(action, 1.0 - slip)] + [(b, share) for b in others]
    first, second = perpendicular_moves(action)
    return [(first, slip / 2.0), (action, 1.0 - slip), (second, slip / 2.0)]


class GridWorld(gym.Env):
    r"""A grid world on an occupancy map: cliff, windy, four rooms, frozen lake, ROS maps.

    ## Description

    The agent moves between the cells of an :class:`~rlnav_edu.maps.OccupancyMap`
    from its start cell to its goal cell. Occupied cells (and the map border)
    block moves; hazard cells (the cliff, frozen-lake holes) punish entry. An
    optional per-column wind (Sutton & Barto 2018, Example 6.5) pushes the agent
    upwards, and an optional slip replaces the chosen move by another one.

    A move is resolved in this order:

    1. **Slip**: with ``slip = p`` the executed move is the chosen one with
       probability 1 − p; otherwise (``slip_model="uniform"``) one of the other
       moves uniformly, or (``slip_model="perpendicular"``) one of the two moves
       at ±90°, p/2 each. ``slip=2/3, slip_model="perpendicular"`` is gymnasium's
       slippery FrozenLake (intended or either perpendicular move, 1/3 each).
    2. **Move**: a move into an occupied cell or off the map leaves the agent in
       place and sets ``info["collision"]``. A diagonal move may not cut a
       corner: both cells it passes beside must be free (else it is blocked, a
       collision too).
    3. **Wind**: the wind of the column the agent was in *before* the move pushes
       it that many cells up, one cell at a time, stopping at an occupied cell or
       the top border (not a collision: the agent did not bump anything). This
       gives the book's 15-step optimum for the windy gridworld.
    4. **Outcome** of the cell reached: the goal gives ``rewards["goal"]`` and
       terminates; a hazard gives ``rewards["hazard"]`` and either sends the
       agent back to the start without ending the episode (map header
       ``hazard: restart``, the cliff) or terminates (``hazard: terminate``,
       frozen-lake holes); any other cell gives ``rewards["step"]``.

    ## Action Space

    ``Discrete(4)``, gymnasium's CliffWalking order: 0 up, 1 right, 2 down,
    3 left. With ``moves=8`` (seed S0's moves) ``Discrete(8)`` adds 4 up-right,
    5 down-right, 6 down-left, 7 up-left. "Up" is towards row 0, i.e. +y in world
    coordinates.

    ## Observation Space

    ``Discrete(n_rows * n_cols)``: the cell index ``s = row * n_cols + col``
    (row-major, row 0 at the top of the map), returned as a Python ``int``.

    ## Starting State

    The map's start cell, always.

    ## Rewards

    ``rewards`` maps ``"step"``, ``"goal"`` and ``"hazard"`` to numbers; the
    defaults −1, −1, −100 are the book's cliff (every step costs −1, the last one
    too). The frozen-lake presets use 0, +1, 0 like gymnasium's FrozenLake.

    ## Episode End

    Terminates on reaching the goal, or a hazard when the map says
    ``hazard: terminate``. The registered presets add gymnasium's ``TimeLimit``
    (truncation), which must not stop bootstrapping.

    ## The model ``P``

    ``P[s][a]`` is a list of ``(prob, next_state, reward, terminated)`` tuples, the
    layout of gymnasium's toy_text environments, exact (slip and wind included;
    outcomes with the same ``(next_state, reward, terminated)`` are merged and
    their probabilities summed). Goal, hazard and occupied cells are absorbing:
    ``P[s][a] = [(1.0, s, 0.0, True)]``. With ``hazard: restart`` the agent is
    never *in* a hazard cell (entering one moves it to the start); such a cell
    is still listed as absorbing, so planners give it the value 0 and it never
    influences a reachable state. ``step`` follows ``P`` exactly, also from these
    cells if ``env.unwrapped.s`` is set to one.

    ## Info

    ``reset`` and ``step`` return ``{"prob", "is_success", "collision"}``:
    ``prob`` is the probability of the outcome that happened (as toy_text; an
    outcome here includes its collision flag, so ``prob`` can be a part of the
    merged ``P`` entry with the same next state),
    ``is_success`` is True when the agent is in the goal cell after the step,
    ``collision`` is True when the executed move bumped an occupied cell or the
    border (or was a blocked corner-cutting diagonal).

    ## Arguments

    ``map``
        An :class:`~rlnav_edu.maps.OccupancyMap`, a bundled map name (``"cliff"``)
        or a path (``.txt`` ASCII or ``.yaml`` ROS). It must have a start and a goal.
    ``moves``
        4 or 8.
    ``slip``
        Probability p in [0, 1] that the executed move is not the chosen one.
    ``slip_model``
        ``"uniform"`` (the other moves, equally likely) or ``"perpendicular"``.
    ``rewards``
        A dict overriding some of ``{"step": -1, "goal": -1, "hazard": -100}``.
    ``render_mode``
        ``None``, ``"ansi"`` (a text grid, the agent drawn as ``@``) or
        ``"rgb_array"`` (an ``(H, W, 3)`` uint8 image).

    The current state is ``env.unwrapped.s`` (an int, writable as in toy_text).

    ## References

    - Sutton, R. S. & Barto, A. G. (2018). *Reinforcement Learning: An
      Introduction*, 2nd ed., Examples 6.5 (windy gridworld) and 6.6 (cliff walking).
    - Sutton, R. S., Precup, D. & Singh, S. (1999). Between MDPs and semi-MDPs.
      *Artificial Intelligence* 112, 181–211 (the four rooms).
    - Gymnasium's ``CliffWalking-v1`` and ``FrozenLake-v1`` (toy_text), whose
      action order and ``P`` layout this environment keeps.

    ## Version History

    - v0: Initial version.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        map: OccupancyMap | str | os.PathLike | None = None,
        moves: int = 4,
        slip: float = 0.0,
        slip_model: str = "uniform",
        rewards: dict[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if map is None:
            raise ValueError("GridWorld needs map=: an OccupancyMap, a bundled map name "
                             "(e.g. 'cliff', 'windy', 'four-rooms') or a path to a .txt/.yaml map file")
        grid = load_map(map)
        missing = [label for label in ("start", "goal") if getattr(grid, label) is None]
        if missing:
            raise ValueError(f"map {grid.name!r} has no {' and no '.join(missing)} cell; a GridWorld "
                             "needs both (ASCII 'S' and 'G', or ROS YAML keys start: and goal:)")
        for label in ("start", "goal"):
            cell = getattr(grid, label)
            if grid.occupied[cell]:
                raise ValueError(f"map {grid.name!r}: the {label} cell {cell} is occupied; "
                                 "expected a free cell")
        if moves not in (4, 8) or isinstance(moves, bool):
            raise ValueError(f"moves={moves!r}; expected 4 (up, right, down, left) or 8 (with diagonals)")
        if isinstance(slip, bool) or not isinstance(slip, int | float) or not 0.0 <= slip <= 1.0:
            raise ValueError(f"slip={slip!r}; expected a probability in [0, 1]")
        if slip_model not in SLIP_MODELS:
            raise ValueError(f"slip_model={slip_model!r}; expected one of {', '.join(SLIP_MODELS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}; expected None or one of "
                             f"{', '.join(self.metadata['render_modes'])}")
        merged = dict(DEFAULT_REWARDS)
        for key, value in (rewards or {}).items():
            if key not in DEFAULT_REWARDS:
                raise ValueError(f"rewards has unknown key {key!r}; expected some of "
                                 f"{', '.join(DEFAULT_REWARDS)}")
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"rewards[{key!r}] = {value!r}; expected a finite number")
            merged[key] = float(value)

        self.map = grid
        self.moves = int(moves)
        self.slip = float(slip)
        self.slip_model = slip_model
        self.rewards = merged
        self.render_mode = render_mode
        self.n_rows, self.n_cols = grid.shape
        self.start_state = grid.start[0] * self.n_cols + grid.start[1]
        self.goal_state = grid.goal[0] * self.n_cols + grid.goal[1]
        self.observation_space = spaces.Discrete(self.n_rows * self.n_cols)
        self.action_space = spaces.Discrete(self.moves)
        self._outcomes, self._cumulative = self._build_model()
        self.P = self._toy_text_model()
        self.s = self.start_state
        self.lastaction: int | None = None
        self._background: np.ndarray | None = None

    # ------------------------------------------------------------- the model
    @staticmethod
    def _moved(blocked, row: int, col: int, d_row: int, d_col: int) -> tuple[int, int, bool]:
        """Cell after one move from (row, col) and whether it was blocked (a collision).

        ``blocked`` is the occupancy grid padded by one occupied cell on every side,
        as nested lists (``blocked[row + 1][col + 1]``): the border counts as a wall.
        """
        target_row, target_col = row + d_row, col + d_col
        if blocked[target_row + 1][target_col + 1]:
            return row, col, True
        if d_row and d_col and (blocked[target_row + 1][col + 1] or blocked[row + 1][target_col + 1]):
            return row, col, True  # no corner cutting: both side cells must be free
        return target_row, target_col, False

    @staticmethod
    def _blown(blocked, row: int, col: int, wind: int) -> int:
        """Row after the wind pushes ``wind`` cells up from (row, col), stopping at walls."""
        for _ in range(wind):
            if blocked[row][col + 1]:  # the padded row index of row - 1
                break
            row -= 1
        return row

    def _build_model(self):
        """Every (s, a): its outcomes ``(prob, next_state, reward, terminated, collision,
        is_success)`` and, where there is more than one, their cumulative probabilities.

        Stored as Python lists of tuples: indexing them with an int is what makes
        ``step`` fast (no per-step array allocation, no categorical sampling of a
        single outcome).
        """
        grid = self.map
        n_cols = self.n_cols
        wind = grid.wind or (0,) * n_cols
        absorbing = (grid.occupied | grid.hazards).tolist()
        restart = grid.hazard_mode == "restart"
        reward_step, reward_goal, reward_hazard = (self.rewards[k] for k in ("step", "goal", "hazard"))
        outcomes: list[list[tuple]] = []
        cumulative: list[list[tuple[float, ...] | None]] = []
        blocked = np.pad(grid.occupied, 1, constant_values=True).tolist()
        hazards = grid.hazards.tolist()
        distributions = [_slip_distribution(a, self.moves, self.slip, self.slip_model)
                         for a in range(self.moves)]
        for s in range(self.observation_space.n):
            row, col = divmod(s, n_cols)
            if absorbing[row][col] or s == self.goal_state:
                loop = (1.0, s, 0.0, True, False, s == self.goal_state)
                outcomes.append([[loop]] * self.moves)
                cumulative.append([None] * self.moves)
                continue
            executed = []
            for d_row, d_col in MOVES[: self.moves]:
                new_row, new_col, collision = self._moved(blocked, row, col, d_row, d_col)
                new_row = self._blown(blocked, new_row, new_col, wind[col])
                next_state = new_row * n_cols + new_col
                if next_state == self.goal_state:
                    executed.append((next_state, reward_goal, True, collision, True))
                elif hazards[new_row][new_col]:
                    executed.append((self.start_state, reward_hazard, False, collision, False) if restart
                                    else (next_state, reward_hazard, True, collision, False))
                else:
                    executed.append((next_state, reward_step, False, collision, False))
            row_outcomes, row_cumulative = [], []
            for distribution in distributions:
                probability: dict[tuple, float] = {}
                for move, prob in distribution:
                    if prob > 0.0:
                        key = executed[move]
                        probability[key] = probability.get(key, 0.0) + prob
                entries = [(prob, *key) for key, prob in probability.items()]
                row_outcomes.append(entries)
                if len(entries) == 1:
                    row_cumulative.append(None)
                else:
                    running, sums = 0.0, []
                    for entry in entries:
                        running += entry[0]
                        sums.append(running)
                    row_cumulative.append(tuple(sums))
            outcomes.append(row_outcomes)
            cumulative.append(row_cumulative)
        return outcomes, cumulative

    def _toy_text_model(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        """``P[s][a]`` in toy_text layout, outcomes differing only in ``collision`` merged."""
        model: dict[int, dict[int, list]] = {}
        for s, row_outcomes in enumerate(self._outcomes):
            model[s] = {}
            for a, entries in enumerate(row_outcomes):
                probability: dict[tuple, float] = {}
                for prob, next_state, reward, terminated, _collision, _success in entries:
                    key = (next_state, reward, terminated)
                    probability[key] = probability.get(key, 0.0) + prob
                model[s][a] = [(prob, *key) for key, prob in probability.items()]
        return model

    # -------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode in the start cell; ``seed`` seeds ``self.np_random`` (``options`` unused)."""
        super().reset(seed=seed)
        self.s = self.start_state
        self.lastaction = None
        return int(self.s), {"prob": 1.0, "is_success": False, "collision": False}

    def step(self, action):
        """One move; see the class docstring for the order slip -> move -> wind -> outcome."""
        if not 0 <= action < self.moves:
            raise ValueError(f"action {action!r} is not in Discrete({self.moves}); "
                             f"expected 0..{self.moves - 1}")
        entries = self._outcomes[self.s][action]
        if len(entries) == 1:
            prob, next_state, reward, terminated, collision, success = entries[0]
        else:
            draw = self.np_random.random()
            cumulative = self._cumulative[self.s][action]
            index, last = 0, len(entries) - 1
            while index < last and draw >= cumulative[index]:
                index += 1
            prob, next_state, reward, terminated, collision, success = entries[index]
        self.s = next_state
        self.lastaction = action
        return next_state, reward, terminated, False, {
            "prob": prob, "is_success": success, "collision": collision}

    # ------------------------------------------------------------ rendering
    def render(self):
        """``"ansi"``: the map as text with the agent as ``@``; ``"rgb_array"``: an image."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; use gymnasium.make(id, "
                            "render_mode='ansi' or 'rgb_array')")
            return None
        if self.render_mode == "ansi":
            return self._render_text()
        return self._render_rgb()

    def _render_text(self) -> str:
        chars = [list(line) for line in self.map.to_ascii().split("\n")]
        row, col = divmod(int(self.s), self.n_cols)
        chars[row][col] = "@"
        out = StringIO()
        if self.lastaction is not None:
            out.write(f"  ({ACTION_NAMES[self.lastaction]})\n")
        out.write("\n".join("".join(line) for line in chars) + "\n")
        return out.getvalue()

    def _cell_pixels(self) -> int:
        return max(1, min(32, 512 // max(self.n_rows, self.n_cols)))

    def _render_rgb(self) -> np.ndarray:
        pixels = self._cell_pixels()
        if self._background is None:
            grid = self.map
            cells = np.empty((*grid.shape, 3), np.uint8)
            cells[:] = _RGB["free"]
            cells[grid.occupied] = _RGB["occupied"]
            cells[grid.hazards & ~grid.occupied] = _RGB["hazard"]
            cells[grid.start] = _RGB["start"]
            cells[grid.goal] = _RGB["goal"]
            self._background = np.repeat(np.repeat(cells, pixels, axis=0), pixels, axis=1)
        image = self._background.copy()
        row, col = divmod(int(self.s), self.n_cols)
        margin = pixels // 5
        image[row * pixels + margin:(row + 1) * pixels - margin,
              col * pixels + margin:(col + 1) * pixels - margin] = _RGB["agent"]
        return image
