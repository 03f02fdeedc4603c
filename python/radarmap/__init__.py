"""radarmap: maps from a small FMCW radar on a mobile robot."""

from radarmap._core import SensorConfig  # noqa: F401
from radarmap.errors import RadarmapError  # noqa: F401

__version__ = "0.1.0"
