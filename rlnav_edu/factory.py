"""Build agents and worlds by name: the tables behind the CLI's ``--algo`` and ``--world``.

Adding an algorithm family is a few lines: write a builder
``builder(env, seed, **options) -> Agent`` that reads the sizes it needs from the
env's spaces (raising :class:`ValueError` via :func:`discrete_sizes` or its own
check when they do not fit), and add one :data:`BUILDERS` entry per algorithm
name. The agent classes themselves go into :data:`rlnav_edu.agents.ALGORITHMS`
(for :func:`rlnav_edu.agents.load_agent`). Worlds get short CLI names in
:data:`WORLDS`; any registered gymnasium id works too.

Every error here is a ``ValueError`` with a one-line message naming the bad
value and what was expected; the CLI prints it and exits with status 2.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import gymnasium as gym

from rlnav_edu.agents import Agent, DoubleQLearning, ExpectedSarsa, QLearning, Sarsa

__all__ = ["BUILDERS", "WORLDS", "agent_factory", "build_tabular", "check_compatible", "discrete_sizes",
           "make_agent", "make_world", "resolve_world"]

#: CLI world name -> (gymnasium id, extra ``gymnasium.make`` keyword arguments).
WORLDS: dict[str, tuple[str, dict[str, Any]]] = {
    "cliff": ("rlnav_edu/CliffWalking-v0", {}),
    "windy": ("rlnav_edu/WindyGridworld-v0", {}),
    "four-rooms": ("rlnav_edu/FourRooms-v0", {}),
    "frozen-4x4": ("rlnav_edu/FrozenLake4x4-v0", {}),
}


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def resolve_world(name: str) -> tuple[str, dict[str, Any]]:
    """``(env_id, env_kwargs)`` for a :data:`WORLDS` name or a registered gymnasium id.

    Raises
    ------
    ValueError
        Neither a world name nor a registered id (the message lists the names).
    """
    import rlnav_edu  # noqa: F401  (registers the rlnav_edu/ ids)

    if name in WORLDS:
        env_id, kwargs = WORLDS[name]
        return env_id, dict(kwargs)
    if name in gym.registry:
        return name, {}
    raise ValueError(f"unknown world {name!r}; expected a world name ({', '.join(WORLDS)}) "
                     "or a registered gymnasium id (e.g. CliffWalking-v1, rlnav_edu/CliffWalking-v0)")


def make_world(name: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` of a :data:`WORLDS` name or gymnasium id (``kwargs`` override)."""
    env_id, env_kwargs = resolve_world(name)
    env_kwargs.update(kwargs)
    return gym.make(env_id, **env_kwargs)


def _world_name(env: gym.Env) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(env.unwrapped).__name__


def discrete_sizes(env: gym.Env, algo: str) -> tuple[int, int]:
    """``(n_states, n_actions)`` of an env with ``Discrete`` observations and actions.

    Raises
    ------
    ValueError
        The observation or action space is not a ``Discrete`` space starting at 0.
    """
    sizes = []
    for label, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, gym.spaces.Discrete) or int(space.start) != 0:
            raise ValueError(f"algorithm {algo!r} needs Discrete observations and actions (starting at 0); "
                             f"world {_world_name(env)!r} has {label} space {_one_line(space)}")
        sizes.append(int(space.n))
    return sizes[0], sizes[1]


def build_tabular(cls: type[Agent], env: gym.Env, seed: int | None, *, alpha: float = 0.5,
                  gamma: float = 1.0, epsilon: float = 0.1) -> Agent:
    """A tabular agent of class ``cls`` sized from the env's ``Discrete`` spaces."""
    n_states, n_actions = discrete_sizes(env, cls.algo)
    return cls(n_states, n_actions, alpha=alpha, gamma=gamma, epsilon=epsilon, seed=seed)


#: Algorithm name -> ``builder(env, seed, **options) -> Agent``.
BUILDERS: dict[str, Callable[..., Agent]] = {
    QLearning.algo: functools.partial(build_tabular, QLearning),
    Sarsa.algo: functools.partial(build_tabular, Sarsa),
    ExpectedSarsa.algo: functools.partial(build_tabular, ExpectedSarsa),
    DoubleQLearning.algo: functools.partial(build_tabular, DoubleQLearning),
}


def make_agent(algo: str, env: gym.Env, seed: int | None, **options: Any) -> Agent:
    """Build the agent ``algo`` for ``env`` through :data:`BUILDERS`.

    Options whose value is None are dropped (an unset CLI flag keeps the
    builder's default); an option the builder does not take is an error.

    Raises
    ------
    ValueError
        Unknown algorithm, an option that does not apply to it, or a space it
        cannot handle (e.g. a tabular algorithm on a ``Box`` observation space).
    """
    if algo not in BUILDERS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of: {', '.join(BUILDERS)}")
    options = {key: value for key, value in options.items() if value is not None}
    try:
        return BUILDERS[algo](env, seed, **options)
    except TypeError as error:
        if "unexpected keyword argument" in str(error):
            bad = str(error).rsplit(" ", 1)[-1]
            raise ValueError(f"option {bad} does not apply to algorithm {algo!r}") from None
        raise


def agent_factory(algo: str, **options: Any) -> Callable[[gym.Env, int], Agent]:
    """A picklable ``f(env, seed) -> agent`` for :func:`rlnav_edu.experiments.compare`.

    Checks the name at once (``ValueError`` if unknown), not in a worker.
    """
    if algo not in BUILDERS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of: {', '.join(BUILDERS)}")
    return functools.partial(make_agent, algo, **options)


def check_compatible(agent: Agent, env: gym.Env) -> None:
    """Check that a (loaded) agent fits the env's spaces, before running it.

    Agents that expose ``n_states`` / ``n_actions`` (tabular) or ``obs_dim``
    (flat ``Box`` observations) are checked against the spaces.

    Raises
    ------
    ValueError
        One line naming the agent's size and the env's space.
    """
    world = _world_name(env)
    if hasattr(agent, "n_states"):
        n_states, n_actions = discrete_sizes(env, agent.algo)
        if (n_states, n_actions) != (agent.n_states, agent.n_actions):
            raise ValueError(f"the {agent.algo!r} agent has a {agent.n_states} x {agent.n_actions} table, "
                             f"world {world!r} has {n_states} states and {n_actions} actions")
        return
    n_actions = getattr(agent, "n_actions", None)
    if n_actions is not None:
        space = env.action_space
        if not isinstance(space, gym.spaces.Discrete) or int(space.n) != int(n_actions):
            raise ValueError(f"the {agent.algo!r} agent has {n_actions} actions, world {world!r} has "
                             f"action space {_one_line(space)}")
    obs_dim = getattr(agent, "obs_dim", None)
    if obs_dim is not None:
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or space.shape != (int(obs_dim),):
            raise ValueError(f"the {agent.algo!r} agent expects observations of shape ({obs_dim},), "
                             f"world {world!r} has observation space {_one_line(space)}")
