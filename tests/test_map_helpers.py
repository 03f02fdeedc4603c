"""Synthesized radar measurements shared by the mapper tests (Table 4.1 axis); no tests here."""

from __future__ import annotations

import math

import numpy as np
from radarmap.measurement import Measurement, Pose2D, SensorMount

RANGE_M = (np.arange(145) * 0.2).astype(np.float32)
BEAMWIDTH_RAD = math.radians(26.0)


def profile(targets_m=(), seed=0, amplitude=100.0) -> np.ndarray:
    """Noise floor ~U(0.5, 1.5) plus one-bin peaks at the given ranges."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.5, 1.5, RANGE_M.size).astype(np.float32)
    for t in targets_m:
        a[int(round(t / 0.2))] = amplitude
    return a


def measurement(x, y, bearing_rad, targets_m=(), seed=0, t_s=None, z=0.5) -> Measurement:
    """A sensor at (x, y) looking along `bearing_rad` (robot facing it, mount yaw 0)."""
    return Measurement(
        seq=seed,
        t_s=float(seed if t_s is None else t_s),
        robot=Pose2D(x, y, bearing_rad),
        mount=SensorMount(0.0, 0.0, z, 0.0),
        pan_rad=0.0,
        beamwidth_rad=BEAMWIDTH_RAD,
        range_m=RANGE_M,
        profile=profile(targets_m, seed),
    )


class MemorySource:
    """An in-memory stand-in for radarmap.sources.open_source(...)."""

    def __init__(self, records):
        self.records = list(records)
        self.metadata = {"kind": "memory"}

    def __len__(self):
        return len(self.records)

    def measurements(self):
        yield from self.records
