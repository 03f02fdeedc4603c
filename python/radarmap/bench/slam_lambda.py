"""Lambda SLAM throughput (docs/slam.md, "Speed"), one core.

slam_measurements_per_s: the built-in `indoor` scene simulated at Table 4.1
(the whole ≈ 61 s run, 3042 measurements with raw IF, its odometry track) through
`radarmap.slam.lambda_slam.run_slam` — detection from the raw IF, submaps,
revisit matching, the GTSAM graph — per round. The map from the estimated
trajectory is the ordinary mapper's cost (`map_measurements_per_s_default_indoor`).
slam_realtime_ratio = that ÷ the sensor's real-time rate (256.08/s). The run
is shorter than the choice among runs needs (4 chunks of 150 s), so that is one run.

slam_chosen_measurements_per_s: the same run cut into 15 s chunks, so that the
SLAM runs with each of its alternative settings and cross-checks every run's
passes (radarmap.slam.cross_check) as it does on a log ten times as long;
slam_chosen_realtime_ratio the same ÷ the real-time rate.
"""

from __future__ import annotations

import numpy as np

from radarmap import SensorConfig
from radarmap.bench.timing import best_rate, settings


def _indoor(quick: bool):
    from radarmap.measurement import Measurement, OdometryPose
    from radarmap.sim import Simulator, builtin_scene

    s = Simulator(builtin_scene("indoor"), config=SensorConfig(), seed=1)
    ms, odo = [], []
    for r in s.run(duration_s=6.0 if quick else None):
        if isinstance(r, Measurement):
            ms.append(r)
        elif isinstance(r, OdometryPose):
            odo.append((r.pose.x_m, r.pose.y_m, r.pose.theta_rad))
    return ms, np.asarray(odo)


def bench(quick: bool = False) -> dict:
    from radarmap.slam.lambda_slam import SlamParams, run_slam

    cfg = SensorConfig()
    ms, odo = _indoor(quick)

    def run() -> int:
        run_slam(ms, odo)
        return len(ms)

    chosen = SlamParams(check_chunk_s=15.0)

    def run_chosen() -> int:
        result = run_slam(ms, odo, chosen)
        if len(result.cross_check) != 1 + len(chosen.alternatives):
            raise RuntimeError("bench: the indoor run is too short to choose among SLAM runs (expected 4 chunks)")
        return len(ms)

    rate = best_rate(run, **settings(quick))
    out = {"slam_measurements_per_s": rate, "slam_realtime_ratio": rate / cfg.max_measurement_rate_hz}
    if not quick:  # the quick run (6 s) is too short to choose among runs
        chosen_rate = best_rate(run_chosen, **settings(quick))
        out |= {"slam_chosen_measurements_per_s": chosen_rate,
                "slam_chosen_realtime_ratio": chosen_rate / cfg.max_measurement_rate_hz}
    return out
