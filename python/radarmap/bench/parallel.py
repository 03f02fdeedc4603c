"""Tile-parallel mapping on Dask (docs/scaling.md), end to end.

The input: a simulated drive through a CARMEN building (the Intel lab's corrected
trajectory, radar sweeping ±70° at 200 measurements/s, profiles only), at least
100 000 measurements (`--quick`: 1000, rough), written as an MCAP log once per run
into a temporary folder. Both sides map it with `--algorithm thesis` at 5 cm and
write every output file:

- one process: `run_map` on the opened log (opening, decoding, mapping, writing);
- 2 workers: `run_map_parallel` on a 2-worker LocalCluster (reading and routing
  by the workers, one unit task per 16 × 16 tiles, merge and writing). The cluster
  is started before the clock (`map_parallel_cluster_start_s` is its start-up).

Keys:
- map_parallel_efficiency_2 = (one-process seconds ÷ 2-worker seconds) ÷ 2;
  map_parallel_efficiency_2_with_start counts the cluster's start-up too.
- map_parallel_single_s, map_parallel_2_workers_s: the two wall times (best of 3, the
  two sides alternating; the idle cluster waits during the one-process runs).
- map_parallel_measurements: the drive's measurements;
  map_parallel_replication: mean units a measurement is replayed in;
  map_parallel_route_s / map_parallel_units_s: the 2-worker run's reading-and-routing
  and unit rounds; map_parallel_unit_measurements_per_cpu_s: routed rows mapped per
  worker-second of the unit round (what docs/scaling.md projects from);
  map_parallel_max_unit_bytes: the largest unit's grid.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from radarmap.bench.timing import pin_single_thread

RATE_HZ = 200.0
FULL_S = 505.0  # ≥ 100 000 measurements at 200/s
QUICK_S = 5.0


def _drive(folder: Path, quick: bool) -> Path | None:
    from radarmap.bench.sim import _building_log
    from radarmap.pipeline.simulate import simulate

    carmen = _building_log()
    if carmen is None:
        return None
    out = folder / "intel-drive.mcap"
    simulate(str(carmen), out, duration_s=QUICK_S if quick else FULL_S, write_raw=False, sweep_deg=70.0,
             rate_hz=RATE_HZ)
    return out


def bench(quick: bool = False) -> dict[str, float]:
    from radarmap.pipeline.map import open_map_source, run_map
    from radarmap.pipeline.parallel_map import dask_client, run_map_parallel

    pin_single_thread()
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="radarmap-bench-parallel-") as tmp:
        folder = Path(tmp)
        log = _drive(folder, quick)
        if log is None:
            return {}
        t0 = time.perf_counter()
        with dask_client(workers=2) as client:
            start_s = time.perf_counter() - t0
            # Alternating, so that a machine whose speed drifts (shared cores) slows both sides alike.
            single, par, runs = [], [], []
            for i in range(1 if quick else 3):
                t0 = time.perf_counter()
                s1 = run_map(open_map_source(log), folder / f"one{i}", "thesis", 0.05, progress=False)
                single.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                runs.append(run_map_parallel(log, folder / f"two{i}", client, "thesis", 0.05, progress=False))
                par.append(time.perf_counter() - t0)
    best = runs[par.index(min(par))]["parallel"]
    t1, t2 = min(single), min(par)
    out["map_parallel_measurements"] = float(s1["measurements"])
    out["map_parallel_single_s"] = t1
    out["map_parallel_2_workers_s"] = t2
    out["map_parallel_cluster_start_s"] = start_s
    out["map_parallel_efficiency_2"] = t1 / t2 / 2
    out["map_parallel_efficiency_2_with_start"] = t1 / (t2 + start_s) / 2
    out["map_parallel_replication"] = float(best["replication"])
    out["map_parallel_route_s"] = float(best["route_s"])
    out["map_parallel_units_s"] = float(best["map_s"])
    out["map_parallel_unit_measurements_per_cpu_s"] = best["routed_rows"] / (best["map_s"] * best["workers"])
    out["map_parallel_max_unit_bytes"] = float(best["max_unit_bytes"])
    return out
