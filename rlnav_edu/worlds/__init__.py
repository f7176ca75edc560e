"""Gymnasium environments built from maps and robots.

Importing this package registers every preset in :mod:`rlnav_edu.worlds.presets`.
"""

from rlnav_edu.worlds import presets as _presets  # noqa: F401  (registration side effect)
