"""rlnav_edu: reinforcement learning for mobile-robot navigation, in numpy.

Importing the package registers its gymnasium environments under the
``rlnav_edu/`` namespace (``gymnasium.make("rlnav_edu/CliffWalking-v0")``).
"""

from rlnav_edu.maps import MapFormatError, OccupancyMap, list_maps, load_map, save_map

__version__ = "0.1.0"

__all__ = [
    "MapFormatError",
    "OccupancyMap",
    "__version__",
    "list_maps",
    "load_map",
    "save_map",
]

from rlnav_edu import worlds as _worlds  # noqa: F401  (registers the environments)
