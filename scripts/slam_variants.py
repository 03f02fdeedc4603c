"""Compares variants of the Lambda SLAM's parameters over odometry seeds on
the report's CARMEN drives (the sensor sweeping as in `radarmap report`'s
poses section): each building is simulated once, its `indoor` odometry drawn
per seed, and every variant run on every seed.

    .venv/bin/python scripts/slam_variants.py default: cal:calibrate_odometry=true --seeds 1-4
    .venv/bin/python scripts/slam_variants.py 'w8:loop_window_rad=0.14' --cases aces --seeds 1,2

The SLAM is chaotic: one wrong loop closure more or less and the trajectory
after it goes another way (docs/slam.md), so a variant is judged by its mean
over seeds, never by one run. A variant is NAME:KEY=VALUE,... of SlamParams'
top-level fields, run as `--poses slam` runs it: choosing among its
alternatives on a long drive (`--one-run`: the variant's run alone). Prints
the ATE per case, variant and seed, then the means;
`--json FILE` writes them too. A development tool, not a claim.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from radarmap.atomic import write_text
from radarmap.eval.trajectory import absolute_trajectory_error
from radarmap.eval.truth import lidar_truth_map
from radarmap.pipeline.carmen_scene import simulated_odometry
from radarmap.pipeline.report.cases import FULL, RESOLUTION_M, carmen_drive, shared_data_dir
from radarmap.pipeline.report.poses import SWEEP_DEG
from radarmap.slam.lambda_slam import SlamParams, run_slam
from score_variants import parse_variant, seeds


def slam_params(name: str, values: dict[str, Any]) -> SlamParams:
    """SlamParams with `values` cast to each field's type (`matcher.KEY` for the
    matcher's own); exits naming a bad key."""
    base = SlamParams()
    types = {f.name: type(getattr(base, f.name)) for f in dataclasses.fields(SlamParams)}
    matcher_types = {f.name: type(getattr(base.matcher, f.name)) for f in dataclasses.fields(base.matcher)}
    out: dict[str, Any] = {}
    matcher: dict[str, Any] = {}
    for key, value in values.items():
        sub = key.removeprefix("matcher.")
        if sub != key and matcher_types.get(sub) in (int, float, bool):
            matcher[sub] = matcher_types[sub](value)
        elif key not in types or types[key] not in (int, float, bool, str):
            sys.exit(f"slam_variants: variant {name!r}: {key!r} is not a SlamParams or matcher number or flag")
        else:
            out[key] = types[key](value)
    if matcher:
        out["matcher"] = dataclasses.replace(base.matcher, **matcher)
    return SlamParams(**out)


def indoor_odometry(truth: np.ndarray, seed: int) -> np.ndarray:
    """The report's simulated wheel odometry (the `indoor` profile) of seed `seed`
    along the truth rows: (n, 3) x, y, θ per measurement."""
    return simulated_odometry(truth, "indoor", seed=seed)[:, 1:4]


def drive(name: str, work: Path) -> tuple[list, np.ndarray]:
    """The building's swept drive, as `radarmap report`'s poses section drives it:
    (measurements, truth rows t, x, y, θ)."""
    log = shared_data_dir() / "carmen" / f"{name}-corrected.log.gz"
    if not log.exists():
        sys.exit(f"slam_variants: {log} not found (expected the shared CARMEN logs)")
    grid = lidar_truth_map(log, resolution_m=RESOLUTION_M)
    ms, _ = carmen_drive(log, grid, FULL, work, SWEEP_DEG)
    truth = np.array([[m.t_s, m.robot.x_m, m.robot.y_m, m.robot.theta_rad] for m in ms])
    return ms, truth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("variants", nargs="*", default=["default:"], help="NAME:KEY=VALUE,...")
    ap.add_argument("--cases", default="intel,aces", help="comma-separated CARMEN buildings")
    ap.add_argument("--seeds", default="1-4", help="odometry seeds: 1-4 or 1,3")
    ap.add_argument("--json", type=Path, help="write the ATEs here")
    ap.add_argument("--one-run", action="store_true",
                    help="each variant's one run (alternatives=()), not the choice among runs --poses slam makes")
    args = ap.parse_args()
    variants = [(n, slam_params(n, v)) for n, v in map(parse_variant, args.variants)]
    if args.one_run:
        variants = [(n, dataclasses.replace(p, alternatives=())) for n, p in variants]
    results: dict[str, dict[str, dict[int, float]]] = {n: {} for n, _ in variants}
    with tempfile.TemporaryDirectory() as work:
        for case in args.cases.split(","):
            ms, truth = drive(case, Path(work))
            for seed in seeds(args.seeds):
                odo = indoor_odometry(truth, seed)
                for name, params in variants:
                    t0 = time.perf_counter()
                    r = run_slam(ms, odo, params)
                    ate = absolute_trajectory_error(np.column_stack([truth[:, 0], r.poses]), truth)["ate_rms_m"]
                    results[name].setdefault(case, {})[seed] = float(ate)
                    s = r.summary()
                    print(f"{case:8s} {name:12s} seed {seed}: ATE {ate:.3f} m  (loops {s['loops_accepted']} accepted, "
                          f"{s['loops_rejected_by_kernel']} rejected; {time.perf_counter() - t0:.0f} s)", flush=True)
    for name, per_case in results.items():
        means = ", ".join(f"{case} {np.mean(list(v.values())):.2f} m" for case, v in per_case.items())
        print(f"MEAN {name:12s} {means}")
    if args.json:
        write_text(args.json, json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
