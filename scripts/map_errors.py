"""Draws where a mapper's map of one of the report's building cases is right
and wrong, cell by cell, against the case's truth (as `radarmap report`
scores it: within 0.3 m, within 8 m of the trajectory): found walls green,
false cells red, missed truth walls dark blue, truth outside the scored
region light blue, cells the map calls free grey. A development picture,
not a claim (docs/mapper.md, "Where the missed walls are").

    .venv/bin/python scripts/map_errors.py aces -o aces-errors.png
    .venv/bin/python scripts/map_errors.py freiburg-101 --algorithm thesis -o f.png
    .venv/bin/python scripts/map_errors.py aces --carmen-mount-yaw-deg 0 -o aces-forward.png
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from radarmap.atomic import atomic_path  # noqa: E402
from radarmap.eval.grid import resample_to  # noqa: E402
from radarmap.eval.metrics import distance_to_set_m, near_trajectory_mask  # noqa: E402
from radarmap.pipeline.report.cases import FULL, case_table, missing_note, shared_data_dir  # noqa: E402
from radarmap.pipeline.report.scoring import NEAR_M, OCCUPIED_THRESH, TOL_M, build_map, case_params  # noqa: E402

COLOURS = {"free": (0.85, 0.85, 0.85), "truth": (0.6, 0.6, 1.0), "missed": (0.1, 0.1, 0.9),
           "found": (0.0, 0.6, 0.0), "false": (0.9, 0.0, 0.0)}


def error_image(case, grid) -> tuple[np.ndarray, dict[str, int]]:
    """RGB [row, col] on the truth's raster and the cell counts per class."""
    t = case.truth
    m = resample_to(grid, t)
    occ = m.known & (m.p >= OCCUPIED_THRESH)
    truth = t.known & (t.p >= OCCUPIED_THRESH)
    near = near_trajectory_mask(t, case.trajectory_xy_m, NEAR_M)
    to_truth = distance_to_set_m(truth, t.resolution_m)
    to_map = distance_to_set_m(occ, t.resolution_m)
    classes = {"free": m.known & (m.p < 0.35), "truth": truth,
               "missed": truth & near & (to_map > TOL_M + 1e-9),
               "found": occ & near & (to_truth <= TOL_M + 1e-9), "false": occ & near & (to_truth > TOL_M + 1e-9)}
    img = np.ones(t.p.shape + (3,))
    for name, mask in classes.items():  # later classes are drawn over earlier ones
        img[mask] = COLOURS[name]
    return img, {k: int(v.sum()) for k, v in classes.items() if k not in ("free", "truth")}


def draw_errors(ax, case, grid, lw: float = 0.3) -> dict[str, int]:
    """The map against the truth on `ax` (cells as `error_image`, the trajectory
    over them, metres on both axes); returns the cell counts per class."""
    img, counts = error_image(case, grid)
    t = case.truth
    (ox, oy), (h, w), r = t.origin_xy_m, t.p.shape, t.resolution_m
    ax.imshow(img, origin="lower", extent=(ox, ox + w * r, oy, oy + h * r), interpolation="nearest")
    ax.plot(case.trajectory_xy_m[:, 0], case.trajectory_xy_m[:, 1], "k-", lw=lw)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", help="a building case of `radarmap report` (e.g. aces, freiburg-101, atrium-sweep)")
    ap.add_argument("--algorithm", default="arc-carving")
    ap.add_argument("-o", "--out", type=Path, required=True, help="PNG to write")
    ap.add_argument("--params", default="", help="KEY=VALUE,... on top of the case's parameters")
    from score_variants import add_case_options, cached_case, case_budget, parse_variant

    add_case_options(ap)
    args = ap.parse_args()
    budget = case_budget(args)

    extra = parse_variant(f"x:{args.params}")[1]
    table = [d for d in case_table(FULL, shared_data_dir()) if d.kind != "oxford"]
    found = [d for d in table if d.name == args.case]
    if not found:
        sys.exit(f"map_errors: case {args.case!r} is invalid (expected one of {', '.join(d.name for d in table)})")
    note = missing_note(found[0])
    if note:
        sys.exit(f"map_errors: {note}")
    with tempfile.TemporaryDirectory() as work:
        case = cached_case(found[0], budget, Path(work), args.cache)
        grid = build_map(case.measurements, args.algorithm, {**case_params(case, args.algorithm), **extra},
                         case.resolution_m)
    t = case.truth
    (ox, oy), (h, w), r = t.origin_xy_m, t.p.shape, t.resolution_m
    fig, ax = plt.subplots(figsize=(14, max(4.0, 14 * h / w + 1)))
    counts = draw_errors(ax, case, grid)
    ax.set_title(f"{case.name}, {args.algorithm}: found {counts['found']} (green), false {counts['false']} (red), "
                 f"missed {counts['missed']} (dark blue) cells\nlight blue: truth not scored; grey: free")
    # The scored region: within NEAR_M of the trajectory.
    lo, hi = case.trajectory_xy_m.min(axis=0) - NEAR_M, case.trajectory_xy_m.max(axis=0) + NEAR_M
    ax.set_xlim(max(lo[0], ox), min(hi[0], ox + w * r))
    ax.set_ylim(max(lo[1], oy), min(hi[1], oy + h * r))
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=80, bbox_inches="tight", format="png")
    print(f"{args.out}: {counts}")


if __name__ == "__main__":
    main()
