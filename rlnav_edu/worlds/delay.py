"""Delay and link outages as wrappers (seed S0): an actuation delay, and tele-operation over a lossy link.

Seed S0 claims its telepresence robot "acts alone" through a 15 s communication delay
and gives no delay model. Two models are built here, both reusable on any world:

* :class:`DelayedAction`: a constant actuation delay of ``k`` steps, the command chosen at
  step ``t`` reaches the motors at step ``t + k``; optionally the ``k`` pending commands
  are appended to the observation (the augmented state of Katsikopoulos & Engelbrecht
  2003, which makes the delayed problem Markov again).
* :class:`LinkOutages` and :class:`TeleopLink`: a scripted operator drives the robot over
  a link with a normal latency and outages of up to 15 s; when the newest command is
  stale the robot stops (``"stop"``), keeps the last command (``"hold"``) or hands control
  to the learned policy (``"shared"``) until the link returns.

Both are re-exported by :mod:`rlnav_edu.worlds.wrappers`.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["TELEOP_MODES", "DelayedAction", "LinkOutages", "PreviousAction", "TeleopLink"]

#: The modes of :class:`TeleopLink`: what the robot does while the operator's command is stale.
TELEOP_MODES = ("stop", "hold", "shared")


def _is_int(value) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def _discrete_action(space: spaces.Discrete, action, where: str) -> int:
    """``action`` as a Python int inside the Discrete ``space``, or a ValueError saying where."""
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action[()]
    if not _is_int(action) or not space.contains(int(action)):
        raise ValueError(f"{where}: action {action!r} is not in {space} (expected an int in "
                         f"[{int(space.start)}, {int(space.start + space.n - 1)}])")
    return int(action)


# ====================================================================== actuation delay
class DelayedAction(gym.Wrapper, gym.utils.RecordConstructorArgs):
    r"""Every command reaches the motors ``delay_steps`` steps after it is chosen.

    ## Description
    The delayed MDP (Katsikopoulos & Engelbrecht 2003, "Markov decision processes with
    delays and asynchronous cost collection", IEEE TAC 48(4), §II, a constant action delay
    :math:`k`): the agent chooses :math:`a_t` at step :math:`t` but the world moves with
    the command chosen :math:`k` steps before,

    .. math::  s_{t+1} \sim P(\cdot \mid s_t, a_{t-k}), \qquad
               r_t = R(s_t, a_{t-k}), \qquad a_{-k}, \dots, a_{-1} = a_\text{init}.

    The observation :math:`s_t` alone is no longer a Markov state: what happens next
    depends on the :math:`k` commands already in flight, which :math:`s_t` does not show
    (two visits to the same :math:`s_t` with different queues move differently). Their
    augmented state

    .. math::  x_t = (s_t,\ a_{t-k}, a_{t-k+1}, \dots, a_{t-1}) \in S \times A^k

    is Markov: :math:`x_{t+1}` is :math:`s_{t+1} \sim P(\cdot \mid s_t, a_{t-k})` with the
    queue shifted by one and :math:`a_t` appended (their Theorem 1: the delayed problem is
    an ordinary MDP on :math:`x`, so its optimal policy maps :math:`x_t` to :math:`a_t`).
    ``augment=True`` gives the learner :math:`x_t` (the queue one-hot); without it the
    learner sees only :math:`s_t` and must infer the queue from its own history (memory:
    a history stack or a GRU).

    ## Action Space
    The inner env's ``Discrete(n)``.

    ## Observation Space
    The inner env's, or with ``augment=True`` (a 1-D ``Box`` of shape ``(d,)``) a ``Box``
    of shape ``(d + k n,)``: the inner observation followed by the one-hot vectors of the
    pending commands, oldest (the next to be applied) first, entries in [0, 1]; the inner
    part keeps its bounds. Its dtype is the inner dtype promoted with ``float32``
    (``float32`` for every rlnav_edu world).

    ## Starting State
    ``reset`` fills the queue with ``k`` copies of ``initial_action`` and resets the
    inner env. ``info["pending_actions"]`` is the queue, a tuple of ``k`` ints, oldest first.

    ## Episode End
    The inner env's. Commands still queued at the end are never applied.

    ## Arguments
    * ``env``: a ``gymnasium.Env`` with a ``Discrete`` action space.
    * ``delay_steps``: :math:`k`, an ``int`` >= 0 (``0``: the inner env unchanged, with
      ``info["pending_actions"] == ()``).
    * ``initial_action``: the command the queue is filled with at reset.
    * ``augment``: append the one-hot queue to the observation.

    Each ``step(a)`` appends ``a`` to the queue, applies the oldest queued command to the
    inner env and returns ``info["pending_actions"]``, the queue after the step.

    ## References
    * K. V. Katsikopoulos and S. E. Engelbrecht (2003), Markov decision processes with
      delays and asynchronous cost collection, IEEE Trans. Automatic Control 48(4), 568-574.
    * Seed S0 (a telepresence robot through a 15 s delay).

    ## Version History
    * v0: initial version.

    Raises
    ------
    ValueError
        ``delay_steps`` negative or not an int (``True`` and ``1.5`` included), or
        ``initial_action`` outside the action space.
    TypeError
        A non-``Discrete`` action space, or ``augment=True`` on a non-``Box`` or
        multi-dimensional observation space.
    """

    def __init__(self, env: gym.Env, delay_steps: int, *, initial_action: int = 0,
                 augment: bool = False) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, delay_steps=delay_steps, initial_action=initial_action,
                                                 augment=augment)
        super().__init__(env)
        if not _is_int(delay_steps) or delay_steps < 0:
            raise ValueError(f"DelayedAction: delay_steps must be an int >= 0 (steps), got {delay_steps!r} "
                             f"({type(delay_steps).__name__})")
        if not isinstance(env.action_space, spaces.Discrete):
            raise TypeError(f"DelayedAction needs a Discrete action space, got {env.action_space}")
        self.delay_steps = int(delay_steps)
        self.initial_action = _discrete_action(env.action_space, initial_action,
                                               "DelayedAction: initial_action")
        self.augment = bool(augment)
        self.n_actions = int(env.action_space.n)
        self._start = int(env.action_space.start)
        self._queue: deque[int] = deque([self.initial_action] * self.delay_steps)
        if self.augment:
            inner = env.observation_space
            if not isinstance(inner, spaces.Box) or len(inner.shape) != 1:
                raise TypeError(f"DelayedAction(augment=True) needs a 1-D Box observation space, got {inner}")
            self._dtype = np.result_type(inner.dtype, np.float32)
            extra = self.delay_steps * self.n_actions
            low = np.concatenate([inner.low.astype(self._dtype), np.zeros(extra, self._dtype)])
            high = np.concatenate([inner.high.astype(self._dtype), np.ones(extra, self._dtype)])
            self._eye = np.eye(self.n_actions, dtype=self._dtype)
            if self.delay_steps:
                self.observation_space = spaces.Box(low, high, dtype=self._dtype)

    @property
    def pending_actions(self) -> tuple[int, ...]:
        """The queued commands, oldest (the next applied) first."""
        return tuple(self._queue)

    def _observation(self, obs):
        if not (self.augment and self.delay_steps):
            return obs
        queue = np.fromiter(self._queue, dtype=np.int64, count=self.delay_steps) - self._start
        return np.concatenate([np.asarray(obs, dtype=self._dtype), self._eye[queue].reshape(-1)])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._queue = deque([self.initial_action] * self.delay_steps)
        info = dict(info)
        info["pending_actions"] = self.pending_actions
        return self._observation(obs), info

    def step(self, action):
        action = _discrete_action(self.action_space, action, "DelayedAction.step")
        if self.delay_steps:
            self._queue.append(action)
            action = self._queue.popleft()
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        info["pending_actions"] = self.pending_actions
        return self._observation(obs), reward, terminated, truncated, info


class PreviousAction(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    r"""Append the one-hot of the action chosen at the previous step to each observation.

    :math:`o'_t = (o_t, \mathbb 1[a_{t-1}])`, zeros at a reset (no action yet). The input of a
    recurrent Q-network in most recurrent RL (R2D2, Kapturowski et al. 2019, feeds the previous
    action and reward): a window of the last ``n`` such observations then holds the agent's
    last ``n`` commands, so with an actuation delay of ``k <= n`` steps (:class:`DelayedAction`,
    inside this wrapper) the pending queue can be read from the window, and memory makes the
    delayed problem Markov again, as the augmented state does.

    ``Box(low, high, (d,))`` observations become ``(d + n_actions,)`` float32 (entries in [0, 1]
    appended); the action space must be ``Discrete``. With ``info_key`` (e.g. ``"applied_action"``
    of :class:`TeleopLink`) the command is read from the step's ``info`` instead, zeros where it
    is None (the robot stood still).
    """

    def __init__(self, env: gym.Env, *, info_key: str | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, info_key=info_key)
        super().__init__(env)
        self.info_key = info_key
        inner = env.observation_space
        if not isinstance(env.action_space, spaces.Discrete):
            raise TypeError(f"PreviousAction needs a Discrete action space, got {env.action_space}")
        if not isinstance(inner, spaces.Box) or len(inner.shape) != 1:
            raise TypeError(f"PreviousAction needs a 1-D Box observation space, got {inner}")
        self.n_actions = int(env.action_space.n)
        self._start = int(env.action_space.start)
        self._dtype = np.result_type(inner.dtype, np.float32)
        low = np.concatenate([inner.low.astype(self._dtype), np.zeros(self.n_actions, self._dtype)])
        high = np.concatenate([inner.high.astype(self._dtype), np.ones(self.n_actions, self._dtype)])
        self.observation_space = spaces.Box(low, high, dtype=self._dtype)
        self._last = np.zeros(self.n_actions, self._dtype)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._last = np.zeros(self.n_actions, self._dtype)
        return super().reset(seed=seed, options=options)

    def step(self, action):
        chosen = _discrete_action(self.action_space, action, "PreviousAction.step")
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.info_key is not None:
            chosen = info.get(self.info_key)
        self._last = np.zeros(self.n_actions, self._dtype)
        if chosen is not None:
            self._last[int(chosen) - self._start] = 1.0
        return self.observation(obs), reward, terminated, truncated, info

    def observation(self, observation):
        return np.concatenate([np.asarray(observation, dtype=self._dtype), self._last])


# ====================================================================== link outages
@dataclass(frozen=True)
class LinkOutages:
    r"""A tele-operation link: a normal one-way latency and random outages of bounded length.

    The model (assumed; S0 gives none beyond "up to 15 s"): outages start as a Poisson
    process during link-up time and last a uniform time,

    .. math::  g_i \sim \operatorname{Exp}(\text{mean\_gap}), \qquad
               d_i \sim \mathcal U[\text{min\_outage}, \text{max\_outage}], \qquad
               s_{i} = e_{i-1} + g_i, \quad e_i = s_i + d_i,

    with :math:`e_0 = 0`, the outages :math:`[s_i, e_i)` [s] in trip time. With
    ``first_at`` the first outage is forced: it starts at ``first_at`` and lasts
    ``max_outage`` (the worst case, so every trip meets it), and the random ones follow
    it. While the link is up a message takes ``latency`` to cross; a message sent during
    an outage is lost. A delay spike of ``D`` s counts as an outage of ``D`` s: what it
    delivers is at least ``D`` s old, the same to a controller as nothing.

    Parameters
    ----------
    max_outage : float
        Longest outage [s] (S0: 15 s).
    min_outage : float
        Shortest random outage [s], ``0 < min_outage <= max_outage``.
    mean_gap : float
        Mean link-up time [s] between outages (``math.inf``: no random outages).
    latency : float
        Normal one-way delay [s] of a message (state up, command down), ``>= 0``.
    first_at : float or None
        Start [s] of a forced first outage of ``max_outage``, or None.
    """

    max_outage: float = 15.0
    min_outage: float = 1.0
    mean_gap: float = 60.0
    latency: float = 0.25
    first_at: float | None = None

    def __post_init__(self) -> None:
        for name in ("max_outage", "min_outage", "mean_gap", "latency"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer) \
                    or math.isnan(value):
                raise ValueError(f"LinkOutages.{name} must be a number of seconds, got {value!r}")
        if not 0 < self.min_outage <= self.max_outage < math.inf:
            raise ValueError(f"LinkOutages: need 0 < min_outage <= max_outage < inf [s], got min_outage="
                             f"{self.min_outage}, max_outage={self.max_outage}")
        if not self.mean_gap > 0:
            raise ValueError(f"LinkOutages.mean_gap must be > 0 s (math.inf: no random outages), got "
                             f"{self.mean_gap}")
        if not 0 <= self.latency < math.inf:
            raise ValueError(f"LinkOutages.latency must be a finite delay >= 0 s, got {self.latency}")
        if self.first_at is not None and (isinstance(self.first_at, bool) or not
                                          isinstance(self.first_at, int | float | np.floating | np.integer)
                                          or not 0 <= self.first_at < math.inf):
            raise ValueError(f"LinkOutages.first_at must be None or a time >= 0 s, got {self.first_at!r}")

    def intervals(self, rng: np.random.Generator, horizon: float) -> list[tuple[float, float]]:
        """The outages ``[(start, end), ...]`` [s] that begin before ``horizon`` [s], in time order.

        All draws come from ``rng`` (two per random outage: the gap, then the duration).
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"LinkOutages.intervals needs a numpy.random.Generator, got {type(rng).__name__}")
        outages: list[tuple[float, float]] = []
        end = 0.0
        if self.first_at is not None and self.first_at < horizon:
            end = float(self.first_at) + float(self.max_outage)
            outages.append((float(self.first_at), end))
        if math.isinf(self.mean_gap):
            return outages
        while True:
            start = end + float(rng.exponential(self.mean_gap))
            if start >= horizon:
                return outages
            end = start + float(rng.uniform(self.min_outage, self.max_outage))
            outages.append((start, end))

    def draw(self, rng: np.random.Generator, n_steps: int, dt: float) -> np.ndarray:
        """Link state per step: ``up[t]`` is True when time ``t dt`` [s] lies in no outage.

        Parameters
        ----------
        rng : numpy.random.Generator
        n_steps : int
            Number of steps of the trip.
        dt : float
            Step length [s].

        Returns
        -------
        numpy.ndarray of bool, shape (n_steps,)
        """
        if not _is_int(n_steps) or n_steps < 0:
            raise ValueError(f"LinkOutages.draw: n_steps must be an int >= 0, got {n_steps!r}")
        if not dt > 0:
            raise ValueError(f"LinkOutages.draw: dt must be > 0 s, got {dt!r}")
        times = np.arange(int(n_steps)) * float(dt)
        up = np.ones(int(n_steps), dtype=bool)
        for start, end in self.intervals(rng, float(n_steps) * float(dt)):
            up[(times >= start) & (times < end)] = False
        return up

    def latency_steps(self, dt: float) -> int:
        """The latency in whole steps: a message arrives at the first step boundary at or after it lands."""
        return math.ceil(self.latency / dt - 1e-9)


# ====================================================================== tele-operation
class TeleopLink(gym.Wrapper, gym.utils.RecordConstructorArgs):
    r"""A scripted operator drives the robot over a link with latency and outages (seed S0).

    ## Description
    The operator (an object with ``reset(info) -> None`` and ``__call__(info) -> int``,
    e.g. an A* path follower) sees the robot's state only as it arrives over the link and
    its commands reach the robot only over the link. In steps of ``dt`` with
    :math:`\lambda` = ``outages.latency_steps(dt)`` and ``up[t]`` from
    :meth:`LinkOutages.draw` (drawn at each reset):

    1. at step :math:`t` the robot sends its state :math:`s_t` (the inner ``info``); it
       reaches the operator at :math:`t + \lambda` if ``up[t]``, else it is lost;
    2. on each state that arrives (at step :math:`\tau`) the operator computes a command
       (it is called on every state that arrives), issued at :math:`\tau`; it reaches the
       robot at :math:`\tau + \lambda` if ``up[τ]``, else it is lost;
    3. the robot keeps the newest delivered command :math:`c` and its issue step
       :math:`\tau_c`; its age is :math:`(t - \tau_c)\,dt` [s] (normally
       :math:`\lambda\,dt`). While the age is at most ``stale_after`` the robot applies
       :math:`c` (controller ``"operator"``). When it is older (an outage):
       ``"stop"``: the robot stands still (controller ``"stop"``); ``"hold"``: it
       re-applies :math:`c` (``"hold"``); ``"shared"``: it applies the ``action`` passed to
       :meth:`step`, the learned policy's choice from the observation (``"policy"``).

    Control returns to the operator :math:`2\lambda` steps after the link returns (a state
    up, a command down). Before the trip the robot has been waiting at its start pose with
    the link up, so at reset the pipes are full: the operator's command for the start state
    is in flight and the start state is on its way up (the operator is called once at reset
    and its first ``λ`` steps answer the start state again; a deterministic operator
    repeats itself).

    Standing still: the S0 commands hold no zero command, so ``"stop"`` does not step the
    inner env. The world is static, so the pose, the scan and the observation stay as they
    were: the step returns the last observation, reward ``0.0``, ``terminated=False``, and
    the last inner ``info`` (``is_success`` and ``collision`` False). Time passes: the
    wrapper counts its own steps and truncates at ``max_steps``. In ``"stop"`` and
    ``"hold"`` the ``action`` argument is ignored (it may be None).

    ## Action Space, Observation Space
    The inner env's (a ``Discrete`` command set; any observation).

    ## Info
    The inner env's ``info`` (it must hold ``"pose"`` and ``"goal"`` for a path-following
    operator) plus ``link_up`` (bool, ``up[t]``), ``command_age`` [s], ``controller``
    (``"operator"``, ``"policy"``, ``"hold"`` or ``"stop"``), ``applied_action`` (int, or
    None when the robot stood still), ``guarded`` (bool: the ``guard`` changed the command) and
    ``time_s`` (trip time after the step, steps x dt [s]). ``reset`` adds ``link_up``
    (``up[0]``) and ``time_s = 0.0``.

    ## Episode End
    The inner env's termination; truncation at ``max_steps`` wrapper steps (default the
    inner env's ``max_steps`` or its registered ``max_episode_steps``).

    ## Arguments
    * ``env``: a NavWorld-like env with ``unwrapped.dt`` [s] and a ``Discrete`` action space.
    * ``operator``: ``reset(info)`` at each episode start, ``operator(info) -> int``.
    * ``mode``: ``"stop"``, ``"hold"`` or ``"shared"`` (:data:`TELEOP_MODES`).
    * ``outages``: a :class:`LinkOutages` (default: 1-15 s outages every 60 s on average,
      0.25 s latency).
    * ``stale_after``: age [s] beyond which a command is stale, at least the normal age
      ``λ dt`` (default 1.0 s).
    * ``max_steps``: the wrapper's time limit [steps].
    * ``guard``: the robot's own safety layer, ``guard(action, info) -> action`` applied to every
      command the robot executes (the operator's, a held one or the policy's), with ``info`` the
      robot's current state (e.g. a :class:`~rlnav_edu.control.SafetyShield`'s ``filter`` on
      ``info["pose"]``); ``info["guarded"]`` says whether it changed the command. Default None.

    The outage schedule is drawn at reset from the wrapper's own generator, seeded by
    ``reset(seed=...)`` (independent of the inner env's stream): same seed, same schedule.
    ``link_up`` holds the current schedule.

    ## References
    * Seed S0 (tele-operation "up to 15 s" of delay; no model given).

    ## Version History
    * v0: initial version.

    Raises
    ------
    ValueError
        A mode outside :data:`TELEOP_MODES`, ``stale_after`` below the normal command
        age, a bad ``max_steps``; in :meth:`step`, an operator command or (in
        ``"shared"``) an action outside the action space.
    TypeError
        An inner env without ``dt`` or a ``Discrete`` action space, an ``outages`` that is
        not a :class:`LinkOutages`, an operator that is not callable.
    """

    def __init__(self, env: gym.Env, operator, *, mode: str = "stop", outages: LinkOutages | None = None,
                 stale_after: float = 1.0, max_steps: int | None = None, guard=None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, operator=operator, mode=mode, outages=outages,
                                                 stale_after=stale_after, max_steps=max_steps, guard=guard)
        super().__init__(env)
        if mode not in TELEOP_MODES:
            raise ValueError(f"TeleopLink: mode={mode!r}; expected one of "
                             f"{', '.join(map(repr, TELEOP_MODES))}")
        if not isinstance(env.action_space, spaces.Discrete):
            raise TypeError(f"TeleopLink needs a Discrete action space (the command set), got "
                            f"{env.action_space}")
        dt = getattr(env.unwrapped, "dt", None)
        if isinstance(dt, bool) or not isinstance(dt, int | float) or not dt > 0:
            raise TypeError(f"TeleopLink needs a world with a step length unwrapped.dt > 0 [s] (a NavWorld), "
                            f"got {type(env.unwrapped).__name__} with dt={dt!r}")
        if not callable(operator) or not callable(getattr(operator, "reset", None)):
            raise TypeError(f"TeleopLink: the operator must have reset(info) and __call__(info) -> int, got "
                            f"{type(operator).__name__}")
        outages = LinkOutages() if outages is None else outages
        if not isinstance(outages, LinkOutages):
            raise TypeError(f"TeleopLink: outages must be a LinkOutages, got {type(outages).__name__}")
        self.dt = float(dt)
        if guard is not None and not callable(guard):
            raise TypeError(f"TeleopLink: guard must be callable as guard(action, info) -> action, got "
                            f"{type(guard).__name__}")
        self.guard = guard
        self.operator = operator
        self.mode = mode
        self.outages = outages
        self.latency_steps = outages.latency_steps(self.dt)
        normal_age = self.latency_steps * self.dt
        if isinstance(stale_after, bool) or not isinstance(stale_after, int | float) \
                or not normal_age <= stale_after < math.inf:
            raise ValueError(f"TeleopLink: stale_after must be a finite age [s] >= the normal command age "
                             f"{normal_age} s (latency {outages.latency} s = {self.latency_steps} steps of "
                             f"{self.dt} s), got {stale_after!r}")
        self.stale_after = float(stale_after)
        if max_steps is None:
            max_steps = getattr(env.unwrapped, "max_steps", None)
            if max_steps is None and env.spec is not None:
                max_steps = env.spec.max_episode_steps
        if not _is_int(max_steps) or max_steps < 1:
            raise ValueError(f"TeleopLink: max_steps must be a positive int (or the inner env must have "
                             f"max_steps), got {max_steps!r}")
        self.max_steps = int(max_steps)
        self.link_up = np.ones(self.max_steps, dtype=bool)
        self._link_rng: np.random.Generator | None = None
        self.steps = 0

    def _operator_command(self, info: dict) -> int:
        command = self.operator(dict(info))
        return _discrete_action(self.action_space, command,
                                f"TeleopLink: operator {type(self.operator).__name__}")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None or self._link_rng is None:
            # Own stream (spawn key 1 of the seed), so the schedule never shifts the world's draws.
            sequence = np.random.SeedSequence(seed, spawn_key=(1,))
            self._link_rng = np.random.Generator(np.random.PCG64(sequence))
        self.link_up = self.outages.draw(self._link_rng, self.max_steps, self.dt)
        self.steps = 0
        self._obs, self._info = obs, dict(info)
        self.operator.reset(dict(info))
        lam = self.latency_steps
        if lam:
            first = self._operator_command(self._info)
            self._uplink: deque = deque([self._info] * lam)
            self._downlink: deque = deque((first, step) for step in range(-lam, 0))
        else:
            self._uplink, self._downlink = deque(), deque()
        self._command, self._issued = None, -math.inf
        out = dict(info)
        out["link_up"] = bool(self.link_up[0])
        out["time_s"] = 0.0
        return obs, out

    def step(self, action):
        if self.mode == "shared" or action is not None:
            action = _discrete_action(self.action_space, action, f"TeleopLink.step (mode {self.mode!r})")
        t = self.steps
        up = bool(self.link_up[t]) if t < self.link_up.size else True
        self._uplink.append(self._info if up else None)
        arrived = self._uplink.popleft()
        command = None if arrived is None else self._operator_command(arrived)
        self._downlink.append(None if command is None or not up else (command, t))
        delivered = self._downlink.popleft()
        if delivered is not None:
            self._command, self._issued = delivered
        age = (t - self._issued) * self.dt
        if self._command is not None and age <= self.stale_after:
            applied, controller = self._command, "operator"
        elif self.mode == "hold" and self._command is not None:
            applied, controller = self._command, "hold"
        elif self.mode == "shared":
            applied, controller = action, "policy"
        else:
            applied, controller = None, "stop"
        guarded = False
        if applied is not None and self.guard is not None:
            safe = _discrete_action(self.action_space, self.guard(applied, dict(self._info)),
                                    f"TeleopLink: guard {type(self.guard).__name__}")
            applied, guarded = safe, safe != applied
        if applied is None:
            obs, reward, terminated, truncated = copy.copy(self._obs), 0.0, False, False
            info = dict(self._info)
            info["is_success"], info["collision"] = False, False
        else:
            obs, reward, terminated, truncated, info = self.env.step(applied)
            self._obs, self._info = obs, dict(info)
            info = dict(info)
        self.steps += 1
        truncated = bool(truncated or (not terminated and self.steps >= self.max_steps))
        info.update(link_up=up, command_age=float(age), controller=controller, applied_action=applied,
                    time_s=self.steps * self.dt, guarded=guarded)
        return obs, reward, terminated, truncated, info
