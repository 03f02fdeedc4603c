"""Writers of radarmap outputs (map files for ROS and for people)."""

from radarmap.sinks.mapfiles import read_map, write_map, write_map_server  # noqa: F401
