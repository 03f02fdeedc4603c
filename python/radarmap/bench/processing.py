"""Range-processing throughput: int16 blocks through the Rust batch function."""

from __future__ import annotations

import numpy as np

from radarmap import SensorConfig, _core
from radarmap.bench.timing import best_rate, settings


def bench(quick: bool = False) -> dict[str, float]:
    cfg = SensorConfig()  # thesis Table 4.1
    rng = np.random.default_rng(0)
    blocks = rng.integers(-2048, 2048, size=(256, cfg.samples), dtype=np.int16)

    def run() -> int:
        _core.range_profiles(cfg, blocks)
        return blocks.shape[0]

    rate = best_rate(run, **settings(quick))
    realtime = cfg.max_measurement_rate_hz
    return {
        "realtime_measurements_per_s": realtime,
        "processing_profiles_per_s": rate,
        "processing_realtime_ratio": rate / realtime,
    }
