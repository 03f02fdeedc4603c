"""Simulator throughput: built-in `indoor` scene at Table 4.1, batch API,
including range processing, one core."""

from __future__ import annotations

import numpy as np

from radarmap import SensorConfig, _core
from radarmap.bench.timing import best_rate, settings

SCENE = "indoor"


def _profiles_done(batch, cfg) -> None:
    """Range-process the batch unless the simulator already did."""
    raw = batch.get("raw_if") if isinstance(batch, dict) else getattr(batch, "raw_if", None)
    prof = batch.get("profile") if isinstance(batch, dict) else getattr(batch, "profile", None)
    if prof is None and raw is not None:
        _core.range_profiles(cfg, np.ascontiguousarray(raw, dtype=np.int16))


def bench(quick: bool = False) -> dict[str, float]:
    from radarmap import sim

    cfg = SensorConfig()
    simulator = sim.Simulator(sim.builtin_scene(SCENE), config=cfg, seed=1)
    n = 64

    def run() -> int:
        _profiles_done(simulator.simulate_batch(n), cfg)
        return n

    rate = best_rate(run, **settings(quick))
    realtime = cfg.max_measurement_rate_hz
    return {
        "realtime_measurements_per_s": realtime,
        "sim_measurements_per_s": rate,
        "sim_realtime_ratio": rate / realtime,
    }
