"""Scores the Lambda SLAM's loop matches against the truth on the report's
CARMEN drives (the sensor sweeping as in `radarmap report`'s poses section):
every loop match the SLAM accepts, its relative pose compared with the true
relative pose of its two anchors.

    .venv/bin/python scripts/loop_matches.py intel                # exact guess
    .venv/bin/python scripts/loop_matches.py aces --seed 1 default: w2:loop_window_m=2

`--seed` absent: the truth is the odometry and no closure is added, so every
loop search starts from an exact guess and what is measured is the matcher
alone (docs/slam.md, "Loop matches with an exact guess"). `--seed N`: the
report's `indoor` odometry of that seed, closures added as the SLAM adds them
(the matches it meets on a drifting estimate). A variant is
NAME:KEY=VALUE,... of SlamParams' top-level fields, as in `slam_variants.py`.
Prints per variant the matches kept, their median error and the shares more
than 0.5 m and 1 m off. A development tool, not a claim.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import radarmap.slam.lambda_slam as lambda_slam
from score_variants import parse_variant
from slam_oracle import Closure, oracle
from slam_variants import drive, indoor_odometry, slam_params


def loop_errors(ms: list, truth: np.ndarray, odometry: np.ndarray, params, add_closures: bool) -> np.ndarray:
    """(k, 2) translation (m) and |heading| (rad) error of each accepted loop
    match against the truth; without `add_closures` the graph keeps none."""
    closures: list[Closure] = []
    # The SLAM's own loop search, observed where it hands a closure to the graph.
    mode = ("none", None) if add_closures else ("observe", None)
    with oracle(truth, mode, closures, optimize=add_closures):
        lambda_slam.run_slam(ms, odometry, params)
    return np.array([(c.error_m, c.heading_error_rad) for c in closures]).reshape(-1, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a CARMEN building of the report (intel, aces)")
    ap.add_argument("variants", nargs="*", default=["default:"], help="NAME:KEY=VALUE,...")
    ap.add_argument("--seed", type=int, help="the `indoor` odometry of this seed, closures added (default: exact guess)")
    args = ap.parse_args()
    variants = [(n, slam_params(n, v)) for n, v in map(parse_variant, args.variants)]
    with tempfile.TemporaryDirectory() as work:
        ms, truth = drive(args.case, Path(work))
    odometry = truth[:, 1:4] if args.seed is None else indoor_odometry(truth, args.seed)
    guess = "exact guess" if args.seed is None else f"indoor odometry, seed {args.seed}"
    for name, params in variants:
        t0 = time.perf_counter()
        e = loop_errors(ms, truth, odometry, params, add_closures=args.seed is not None)
        if len(e) == 0:
            print(f"{args.case} {name}: no loop match accepted ({guess})", file=sys.stderr)
            continue
        print(f"{args.case} {name:12s} ({guess}): {len(e)} matches, median {np.median(e[:, 0]):.2f} m, "
              f"> 0.5 m {100 * np.mean(e[:, 0] > 0.5):.0f} %, > 1 m {100 * np.mean(e[:, 0] > 1.0):.0f} %, "
              f"median heading {np.degrees(np.median(e[:, 1])):.1f}° ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
