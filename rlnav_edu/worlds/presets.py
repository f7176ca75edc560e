"""Named worlds as data, registered with gymnasium under the ``rlnav_edu/`` namespace.

Each preset is a keyword set for one environment class; registration uses string
entry points, so importing this module is cheap and environments are built lazily
by ``gymnasium.make``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: id -> (entry point, max_episode_steps, kwargs). Tests iterate over this table.
PRESETS: dict[str, tuple[str, int | None, dict]] = {}


def _register_all() -> None:
    for env_id, (entry_point, max_steps, kwargs) in PRESETS.items():
        if env_id in registry:
            continue
        register(id=env_id, entry_point=entry_point, max_episode_steps=max_steps, kwargs=kwargs)


_register_all()
