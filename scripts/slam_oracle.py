"""Bounds what the Lambda SLAM's loop closures could give: the SLAM run on the
report's CARMEN drives (`indoor` odometry, the sensor sweeping) with each loop
closure it adds judged, or replaced, by the truth (docs/slam.md, "What
perfect closures would give").

    .venv/bin/python scripts/slam_oracle.py intel none truth drop:0.3 truth-kept:0.3 --seeds 1
    .venv/bin/python scripts/slam_oracle.py aces truth --seeds 1-4 --set loop_radius_m=8,loop_window_m=5

Modes, per loop closure the SLAM hands to its graph (its search, refusals and
re-optimisation unchanged):
- `none`: the SLAM as it is;
- `truth[:SIGMA_M]`: its relative pose replaced by the truth's, σ SIGMA_M
  (default 0.05 m) across and along, the heading σ the SLAM's floor (45°):
  perfect matches at the places and times the SLAM matched;
- `drop:TOL`: kept only if within TOL m of the truth (a perfect outlier test);
- `truth-kept:TOL`: kept only if within TOL m, and then replaced by the truth
  (σ 0.2 m): perfect matches, but only where the matcher was right;
- `observe`: every closure recorded, none added (scripts/loop_matches.py: with
  the truth as odometry, the matcher alone).
Prints the ATE per seed and mode with the closures added. A development tool,
not a claim.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
import radarmap.slam.lambda_slam as lambda_slam
from radarmap.eval.trajectory import absolute_trajectory_error
from radarmap.slam import poses as P
from radarmap.slam.graph import Constraint
from score_variants import parse_variant, seeds
from slam_variants import drive, indoor_odometry, slam_params

MODES = ("none", "truth", "drop", "truth-kept", "observe")


def parse_mode(text: str) -> tuple[str, float | None]:
    """'truth:0.1' → ('truth', 0.1); exits naming a bad mode."""
    kind, _, arg = text.partition(":")
    try:
        value = float(arg) if arg else None
    except ValueError:
        value = None
        kind = ""
    needs_arg = kind in ("drop", "truth-kept")
    if kind not in MODES or (needs_arg and value is None) or (kind in ("none", "observe") and arg):
        sys.exit(f"slam_oracle: mode {text!r} is not none, truth[:SIGMA_M], drop:TOL, truth-kept:TOL or observe")
    return kind, value


def judged(c: Constraint, truth_delta: np.ndarray, error_m: float, mode: tuple[str, float | None]
           ) -> Constraint | None:
    """The closure as `mode` hands it to the graph (None: dropped); `error_m`
    is its translation's distance from `truth_delta`."""
    kind, arg = mode
    if kind == "none":
        return c
    if kind == "observe":
        return None
    if kind in ("drop", "truth-kept") and error_m > arg:
        return None
    if kind == "drop":
        return c
    sigma_m = (arg if arg is not None else 0.05) if kind == "truth" else 0.2
    heading_var = lambda_slam.SlamParams().loop_sigma_rad_min ** 2
    return Constraint(c.i, c.j, tuple(truth_delta), np.diag([sigma_m ** 2, sigma_m ** 2, heading_var]), "loop",
                      robust=True)


@dataclass(frozen=True)
class Closure:
    """A loop closure the SLAM handed to its graph, against the truth."""

    new: int                  # measurement index of its new anchor
    old: int                  # … of its old one
    error_m: float            # its translation's distance from the truth's, as the SLAM matched it
    heading_error_rad: float  # |its heading − the truth's|
    kept: bool                # handed on to the graph (by `judged`)


@contextlib.contextmanager
def oracle(truth: np.ndarray, mode: tuple[str, float | None], closures: list[Closure], optimize: bool = True
           ) -> Iterator[None]:
    """While inside, every loop closure goes through `judged` and is recorded in
    `closures`; `optimize` False: the graph is never re-optimised (nothing moves
    with no closure added, and the loop search runs faster)."""
    init, add, opt = lambda_slam._Slam.__init__, lambda_slam.PoseGraph.add, lambda_slam.PoseGraph.optimize
    current: list = []

    def init_watched(slam, *a, **k):
        init(slam, *a, **k)
        current[:] = [slam]

    def add_judged(graph, c):
        if c.kind == "loop":
            segs = current[0].segs
            truth_delta = P.between(truth[segs[c.i][0], 1:4], truth[segs[c.j][0], 1:4])
            d = np.asarray(c.delta) - truth_delta
            error_m = float(np.hypot(d[0], d[1]))
            out = judged(c, truth_delta, error_m, mode)
            closures.append(Closure(segs[c.j][0], segs[c.i][0], error_m, float(abs(P.wrap(d[2]))), out is not None))
            if out is None:
                return None
            c = out
        return add(graph, c)

    lambda_slam._Slam.__init__, lambda_slam.PoseGraph.add = init_watched, add_judged
    if not optimize:
        lambda_slam.PoseGraph.optimize = lambda graph, *a, **k: dict(graph.estimate)
    try:
        yield
    finally:
        lambda_slam._Slam.__init__, lambda_slam.PoseGraph.add, lambda_slam.PoseGraph.optimize = init, add, opt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a CARMEN building of the report (intel, aces)")
    ap.add_argument("modes", nargs="*", default=["none", "truth"], help="none, truth[:SIGMA_M], drop:TOL, truth-kept:TOL")
    ap.add_argument("--seeds", default="1", help="odometry seeds: 1-4 or 1,3")
    ap.add_argument("--set", default="", help="SlamParams overrides KEY=VALUE,... (as slam_variants' variants)")
    args = ap.parse_args()
    params = slam_params("--set", parse_variant(f"set:{args.set}")[1])
    modes = [(text, parse_mode(text)) for text in args.modes]  # a bad mode exits before the simulation
    with tempfile.TemporaryDirectory() as work:
        ms, truth = drive(args.case, Path(work))
    for seed in seeds(args.seeds):
        odometry = indoor_odometry(truth, seed)
        for text, mode in modes:
            closures: list[Closure] = []
            t0 = time.perf_counter()
            with oracle(truth, mode, closures):
                r = lambda_slam.run_slam(ms, odometry, params)
            ate = absolute_trajectory_error(np.column_stack([truth[:, 0], r.poses]), truth)["ate_rms_m"]
            added = [c for c in closures if c.kept]
            worst = f", the matcher's error up to {max(c.error_m for c in added):.2f} m" if added else ""
            print(f"{args.case} seed {seed} {text:16s}: ATE {ate:.3f} m, {len(added)} closures added{worst} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
