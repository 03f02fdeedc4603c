"""What a log records about its run (radarmap.v1.RunInfo in Python form)."""

from __future__ import annotations

from dataclasses import dataclass, field

from radarmap._core import SensorConfig


@dataclass(frozen=True)
class RunInfo:
    source: str = "record"          # "simulate", "record", ...
    scene_name: str = ""
    seed: int = 0
    scene_yaml: str = ""            # the scene as simulated, for reproduction
    config: SensorConfig = field(default_factory=SensorConfig)
    radarmap_version: str = ""      # filled in by the recorder when empty
