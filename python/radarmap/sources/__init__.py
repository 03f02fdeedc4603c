"""Readers that turn recorded files into radarmap records.

    src = open_source("intel-corrected.log.gz")
    for rec in src.measurements(): ...      # Measurement / LaserScan, time order
    src.metadata, src.ground_truth_poses()

Formats register with `register_source`; see docs/sources.md.
"""

from radarmap.sources.base import (  # noqa: F401
    Source,
    Trajectory,
    open_source,
    register_source,
    registered_sources,
)
from radarmap.sources.boreas import BoreasRadarSource  # noqa: F401
from radarmap.sources.carmen import CarmenSource  # noqa: F401
from radarmap.sources.mcap import McapSource  # noqa: F401
from radarmap.sources.mulran import MulranRadarSource  # noqa: F401
from radarmap.sources.oxford import OxfordRadarSource  # noqa: F401
from radarmap.sources.radiate import RadiateSource  # noqa: F401
from radarmap.sources.rosbag import RosbagSource  # noqa: F401
