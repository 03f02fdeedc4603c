"""Simulator throughput, batch API including range processing, one core (the
simulator is single-threaded): the built-in `indoor` scene at Table 4.1, and a
real building, the CARMEN Intel lab (≈ 1000 wall pieces from its lidar map,
its corrected drive, radar side-facing), when ../shared/data has the log."""

from __future__ import annotations

import sys

import numpy as np

from radarmap import SensorConfig, _core
from radarmap.bench.timing import best_rate, settings

SCENE = "indoor"
BUILDING_LOG = ("carmen", "intel-corrected.log.gz")


def _profiles_done(batch, cfg) -> None:
    """Range-process the batch unless the simulator already did."""
    raw = batch.get("raw_if") if isinstance(batch, dict) else getattr(batch, "raw_if", None)
    prof = batch.get("profile") if isinstance(batch, dict) else getattr(batch, "profile", None)
    if prof is None and raw is not None:
        _core.range_profiles(cfg, np.ascontiguousarray(raw, dtype=np.int16))


def _rate(simulator, cfg, quick: bool) -> float:
    n = 64

    def run() -> int:
        _profiles_done(simulator.simulate_batch(n), cfg)
        return n

    return best_rate(run, **settings(quick))


def _building_log():
    """The building's CARMEN log, or None (with a note on stderr) when the shared data is absent."""
    import os
    from pathlib import Path

    env = os.environ.get("RADARMAP_SHARED_DATA")
    root = Path(env) if env else Path(__file__).resolve().parents[3] / ".." / "shared" / "data"
    path = root.joinpath(*BUILDING_LOG).resolve()
    if not path.is_file():
        print(f"bench sim: sim_measurements_per_s_building skipped: {path} not found "
              "(set RADARMAP_SHARED_DATA to the data directory)", file=sys.stderr)
        return None
    return path


def building_bench(cfg, quick: bool) -> dict[str, float]:
    """`sim_measurements_per_s_building`: the Intel lab (scene built outside the timing)."""
    from radarmap import sim
    from radarmap.pipeline.carmen_scene import carmen_scene

    path = _building_log()
    if path is None:
        return {}
    scene = carmen_scene(path)
    simulator = sim.Simulator(sim.load_scene(scene), config=cfg, seed=1)
    n_walls = len(scene.get("walls", []))
    rate = _rate(simulator, cfg, quick)
    print(f"bench sim: building = {path.name} ({n_walls} walls), simulate_batch incl. range profiles, "
          f"one core, best round along the drive from its start: {rate:.0f} measurements/s", file=sys.stderr)
    return {"sim_measurements_per_s_building": rate}


def bench(quick: bool = False) -> dict[str, float]:
    from radarmap import sim

    cfg = SensorConfig()
    rate = _rate(sim.Simulator(sim.builtin_scene(SCENE), config=cfg, seed=1), cfg, quick)
    realtime = cfg.max_measurement_rate_hz
    return {
        "realtime_measurements_per_s": realtime,
        "sim_measurements_per_s": rate,
        "sim_realtime_ratio": rate / realtime,
        **building_bench(cfg, quick),
    }
