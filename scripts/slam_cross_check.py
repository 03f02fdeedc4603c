"""Would a truth-free check pick the better of several SLAM runs? Each run's
trajectory is cut into chunks of `--chunk-s`; each chunk's measurements are
checked against the arc-carving map of every other chunk but its neighbours
(other passes through the building): the share of first echoes within
`--tol` of the first occupied cell along the boresight, where the ray meets
that map at all. A drifted pass disagrees with the map the other passes
built (docs/slam.md, "A cross-check between passes").

    .venv/bin/python scripts/slam_cross_check.py seattle --seeds 1-4
    .venv/bin/python scripts/slam_cross_check.py aces --seeds 1,2 default: w5:loop_window_m=5

Runs every variant (NAME:KEY=VALUE,... as in slam_variants.py; default: five
neighbouring settings of the loop search) on every seed, prints each run's
ATE and agreement, then per tolerance the mean ATE of the run the check
picks against the default's and the best's. A development tool, not a claim.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from radarmap.eval.grid import Grid
from radarmap.eval.trajectory import absolute_trajectory_error
from radarmap.mapping.carving import CarvingBackend
from radarmap.measurement import reposed
from radarmap.pipeline.report.scoring import build_map
from radarmap.slam.detections import _chunks, _targets
from radarmap.slam.lambda_slam import run_slam
from score_variants import parse_variant, seeds
from slam_variants import drive, indoor_odometry, slam_params

VARIANTS = ["default:", "r8w5:loop_radius_m=8,loop_window_m=5", "r2.5:loop_radius_m=2.5", "st1:strongest=1",
            "k2:kernel_k=2"]
OCCUPIED = 0.65
MAX_RANGE_M = 10.0


def first_echo_m(ms: list) -> np.ndarray:
    """Each measurement's nearest detection (m; NaN without one), by the arc-carving front end."""
    backend = CarvingBackend(0.05, {})
    out = np.full(len(ms), np.nan)
    for a, b in _chunks(ms):
        t = _targets(backend, ms[a:b])
        o, r = np.asarray(t["offsets"]), np.asarray(t["range_m"])
        for k in np.flatnonzero(np.diff(o) > 0):
            out[a + k] = r[o[k]:o[k + 1]].min()
    return out


def boresight_ranges(ms: list, occupied: Grid) -> np.ndarray:
    """Range (m) of the first cell of `occupied` (p 1) along each measurement's
    boresight, at its own pose (inf: none within MAX_RANGE_M)."""
    sensor = np.array([m.sensor_xy_m for m in ms]).reshape(-1, 2)
    bearing = np.array([m.bearing_rad for m in ms])
    steps = np.arange(0.3, MAX_RANGE_M, occupied.resolution_m / 2)
    row, col, inside = occupied.cell_of(sensor[:, :1] + steps * np.cos(bearing)[:, None],
                                        sensor[:, 1:] + steps * np.sin(bearing)[:, None])
    hit = inside & (occupied.p[np.clip(row, 0, occupied.shape[0] - 1), np.clip(col, 0, occupied.shape[1] - 1)] > 0)
    return np.where(hit.any(axis=1), steps[np.argmax(hit, axis=1)], np.inf)


def agreement(ms: list, poses: np.ndarray, first_m: np.ndarray, chunk_s: float, tols_m: list[float],
              res_m: float = 0.1) -> list[float]:
    """Per tolerance, the share of first echoes that agree with the other passes' map (module docstring)."""
    t = np.array([m.t_s for m in ms])
    chunk = ((t - t[0]) // chunk_s).astype(int)
    agree, counted = np.zeros(len(tols_m)), 0
    for k in np.unique(chunk):
        other, mine = np.flatnonzero(np.abs(chunk - k) > 1), np.flatnonzero(chunk == k)
        if len(other) < 100:
            continue
        g = build_map(reposed([ms[i] for i in other], poses[other]), "arc-carving", {}, res_m)
        occupied = Grid(((g.p >= OCCUPIED) & g.known).astype(float), g.known, g.origin_xy_m, g.resolution_m)
        mine = mine[np.isfinite(first_m[mine]) & (first_m[mine] <= MAX_RANGE_M)]
        rhat = boresight_ranges(reposed([ms[i] for i in mine], poses[mine]), occupied)
        met = np.isfinite(rhat)  # only where the other passes' map lies on the ray: the overlap
        err = np.abs(rhat[met] - first_m[mine][met])
        agree += np.array([np.sum(err <= tol) for tol in tols_m])
        counted += int(met.sum())
    return list(agree / max(counted, 1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a CARMEN building (intel, aces, seattle, freiburg-101)")
    ap.add_argument("variants", nargs="*", default=VARIANTS, help="NAME:KEY=VALUE,...")
    ap.add_argument("--seeds", default="1-4", help="odometry seeds: 1-4 or 1,3")
    ap.add_argument("--chunk-s", type=float, default=150.0, help="chunk length (s)")
    ap.add_argument("--tol", default="0.3,0.6", help="agreement tolerances (m), comma-separated")
    args = ap.parse_args()
    tols = [float(v) for v in args.tol.split(",")]
    variants = [(n, slam_params(n, v)) for n, v in map(parse_variant, args.variants)]
    with tempfile.TemporaryDirectory() as work:
        ms, truth = drive(args.case, Path(work))
    first_m = first_echo_m(ms)
    print(f"{args.case} truth: agreement " + " / ".join(
        f"{a:.3f}" for a in agreement(ms, truth[:, 1:4], first_m, args.chunk_s, tols)), flush=True)
    picked, default, best = np.zeros(len(tols)), 0.0, 0.0
    chosen = list(seeds(args.seeds))
    for seed in chosen:
        odometry = indoor_odometry(truth, seed)
        runs = []
        for name, params in variants:
            poses = run_slam(ms, odometry, params).poses
            ate = absolute_trajectory_error(np.column_stack([truth[:, 0], poses]), truth)["ate_rms_m"]
            runs.append((name, ate, agreement(ms, poses, first_m, args.chunk_s, tols)))
            print(f"{args.case} seed {seed} {name:8s}: ATE {ate:.2f} m, agreement "
                  + " / ".join(f"{a:.3f}" for a in runs[-1][2]), flush=True)
        picked += [max(runs, key=lambda r: r[2][i])[1] for i in range(len(tols))]
        default += runs[0][1]
        best += min(r[1] for r in runs)
    n = len(chosen)
    picks = ", ".join(f"picked at {tol:g} m {v / n:.2f} m" for tol, v in zip(tols, picked))
    print(f"MEAN {args.case}: first variant {default / n:.2f} m, {picks}, best {best / n:.2f} m")


if __name__ == "__main__":
    main()
