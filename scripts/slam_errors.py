"""Draws where the Lambda SLAM's trajectory is wrong on one of the report's
CARMEN drives: each pose's position error after the rigid alignment (as the
ATE aligns), over time and along the building, with every loop closure the
SLAM added marked by its own error against the truth (green within 0.3 m,
orange within 1 m, red beyond); prints the error's percentiles and how much
of the squared error the worst tenth of the time holds.

    .venv/bin/python scripts/slam_errors.py intel --seed 1 -o intel-errors.png
    .venv/bin/python scripts/slam_errors.py aces --seed 2 --params loop_window_m=2 -o a.png

The drive and odometry are `slam_variants.py`'s (the report's sweeping
sensor, the `indoor` odometry of `--seed`); `--params` are SlamParams'
top-level fields. A development picture, not a claim (docs/slam.md, "Where
the intel ATE comes from").
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from radarmap.atomic import atomic_path  # noqa: E402
from radarmap.eval.trajectory import aligned_errors  # noqa: E402
from radarmap.slam.lambda_slam import run_slam  # noqa: E402
from score_variants import parse_variant  # noqa: E402
from slam_oracle import Closure, oracle  # noqa: E402
from slam_variants import drive, indoor_odometry, slam_params  # noqa: E402

CLOSURE_COLOURS = ("tab:green", "tab:orange", "tab:red")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a CARMEN building of the report (intel, aces)")
    ap.add_argument("--seed", type=int, default=1, help="the `indoor` odometry's seed")
    ap.add_argument("--params", default="", help="KEY=VALUE,... of SlamParams")
    ap.add_argument("-o", "--out", type=Path, required=True, help="PNG to write")
    args = ap.parse_args()
    params = slam_params("params", parse_variant(f"x:{args.params}")[1])
    with tempfile.TemporaryDirectory() as work:
        ms, truth = drive(args.case, Path(work))
    odometry = indoor_odometry(truth, args.seed)
    closures: list[Closure] = []
    with oracle(truth, ("none", None), closures):
        result = run_slam(ms, odometry, params)
    ref, est, err, _, _ = aligned_errors(np.column_stack([truth[:, 0], result.poses]), truth)
    ate = float(np.sqrt(np.mean(err ** 2)))
    worst = np.sort(err ** 2)[::-1]
    p50, p90, p99 = np.percentile(err, [50, 90, 99])
    print(f"{args.case} seed {args.seed}: ATE {ate:.3f} m; error median {p50:.2f} m, 90 % {p90:.2f} m, "
          f"99 % {p99:.2f} m; > 0.3 m {100 * np.mean(err > 0.3):.0f} %, > 1 m {100 * np.mean(err > 1):.0f} %; "
          f"the worst 10 % of the time holds {100 * worst[:len(worst) // 10].sum() / worst.sum():.0f} % "
          "of the squared error")
    fig, (ax_t, ax_xy) = plt.subplots(1, 2, figsize=(16, 7))
    ax_t.plot(ref[:, 0], err)
    ax_t.set_ylabel("position error after alignment [m]")
    ax_t.set_title(f"{args.case}, indoor odometry seed {args.seed}: --poses slam, ATE {ate:.2f} m")
    dots = ax_xy.scatter(ref[:, 1], ref[:, 2], c=err, s=1, cmap="viridis", vmax=2.0)
    ax_xy.plot(est[:, 1], est[:, 2], "r-", lw=0.2)
    for c in closures:
        colour = CLOSURE_COLOURS[int(c.error_m > 0.3) + int(c.error_m > 1.0)]
        ax_t.axvline(truth[c.new, 0], color=colour, lw=0.6, alpha=0.6, zorder=0)
        ax_xy.plot(truth[[c.old, c.new], 1], truth[[c.old, c.new], 2], "o", color=colour, ms=3)
    bad = np.array([c.error_m > 1.0 for c in closures], dtype=bool)
    quarter = np.array([min(3, 4 * c.new // len(truth)) for c in closures], dtype=int)
    per_quarter = " / ".join(f"{np.sum(bad & (quarter == k))} of {np.sum(quarter == k)}" for k in range(4))
    print(f"loop closures more than 1 m off, per quarter of the drive: {per_quarter}")
    ax_t.set_xlabel(f"t [s]; lines: the {len(closures)} loop closures (green ≤ 0.3 m, orange ≤ 1 m, red: {bad.sum()} > 1 m)")
    ax_xy.set_aspect("equal")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.set_title("truth coloured by the error; red: the SLAM, aligned;\ndots: the loop closures' two anchors")
    fig.colorbar(dots, ax=ax_xy).set_label("position error [m] (clipped at 2)")
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=60, bbox_inches="tight", format="png")
    print(f"{args.out}")


if __name__ == "__main__":
    main()
