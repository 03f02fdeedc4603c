"""Would a truth-free check pick the better of several SLAM runs? Each run's
trajectory is cut into chunks of `--chunk-s`; each chunk's measurements are
checked against the arc-carving map of every other chunk but its neighbours
(other passes through the building): the share of nearest echoes within
`--tol` of the first occupied cell along the boresight, where the ray meets
that map at all (radarmap.slam.cross_check, which run_slam chooses by). A
drifted pass disagrees with the map the other passes built (docs/slam.md,
"A cross-check between passes").

    .venv/bin/python scripts/slam_cross_check.py seattle --seeds 1-4
    .venv/bin/python scripts/slam_cross_check.py aces --seeds 1,2 default: w5:loop_window_m=5

Runs every variant (NAME:KEY=VALUE,... as in slam_variants.py; default: the
runs run_slam chooses among, the defaults and each of SlamParams.alternatives)
alone on every seed, prints each run's ATE and agreement, then per tolerance
the mean ATE of the run the check picks against the default's and the
best's. A development tool, not a claim.
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
from radarmap.eval.trajectory import absolute_trajectory_error
from radarmap.slam.cross_check import PassCheck, share_within
from radarmap.slam.lambda_slam import ALTERNATIVES, run_slam
from score_variants import parse_variant, seeds
from slam_variants import drive, indoor_odometry, slam_params

# By default the runs run_slam chooses among: the defaults and each of its alternatives.
VARIANTS = ["default:"] + [f"alt{k + 1}:" + ",".join(f"{key}={value}" for key, value in alt.items())
                           for k, alt in enumerate(ALTERNATIVES)]


def agreement(check: PassCheck, poses: np.ndarray, chunk_s: float, tols_m: list[float]) -> list[float]:
    """Per tolerance, the share of nearest echoes that agree with the other passes' map."""
    errors_m, _ = check.errors_m(poses, chunk_s)
    return [share_within(errors_m, tol) for tol in tols_m]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a CARMEN building (intel, aces, seattle, freiburg-101)")
    ap.add_argument("variants", nargs="*", default=VARIANTS, help="NAME:KEY=VALUE,...")
    ap.add_argument("--seeds", default="1-4", help="odometry seeds: 1-4 or 1,3")
    ap.add_argument("--chunk-s", type=float, default=150.0, help="chunk length (s)")
    ap.add_argument("--tol", default="0.3,0.45,0.6", help="agreement tolerances (m), comma-separated")
    args = ap.parse_args()
    tols = [float(v) for v in args.tol.split(",")]
    # each variant alone: the script compares single runs, as run_slam's own choice does
    variants = [(n, replace(slam_params(n, v), alternatives=())) for n, v in map(parse_variant, args.variants)]
    with tempfile.TemporaryDirectory() as work:
        ms, truth = drive(args.case, Path(work))
    check = PassCheck(ms)
    print(f"{args.case} truth: agreement " + " / ".join(
        f"{a:.3f}" for a in agreement(check, truth[:, 1:4], args.chunk_s, tols)), flush=True)
    picked, default, best = np.zeros(len(tols)), 0.0, 0.0
    chosen = list(seeds(args.seeds))
    for seed in chosen:
        odometry = indoor_odometry(truth, seed)
        runs = []
        for name, params in variants:
            poses = run_slam(ms, odometry, params).poses
            ate = absolute_trajectory_error(np.column_stack([truth[:, 0], poses]), truth)["ate_rms_m"]
            runs.append((name, ate, agreement(check, poses, args.chunk_s, tols)))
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
