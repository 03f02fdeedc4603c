"""Scores the default mapper on the report's building cases with the truth's
walls handed in as the second pass's occluders (instead of the first pass's
own reflectors): how much better the maps would be if the occlusion test knew
the walls. A development measurement, not a claim (docs/mapper.md, "Oracle
occluders").

    .venv/bin/python scripts/oracle_occluders.py [--cases intel,aces]

Each truth wall cell becomes a reflector cell at the mapper's resolution, its
orientation bin the truth's normal (gradient of the smoothed wall raster).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from radarmap.eval.grid import Grid
from radarmap.mapping import Mapper
from radarmap.pipeline.report.cases import FULL, build_case, case_table, missing_note, shared_data_dir
from radarmap.pipeline.report.scoring import case_params, score_case
from scipy import ndimage

ORIENTATION_BINS = 8


def truth_reflector_cells(truth: Grid, resolution_m: float) -> list[tuple[int, int, int]]:
    """(col, row, orientation bin) of every truth wall cell, world-anchored at `resolution_m`."""
    occ = truth.p >= 0.5
    gy, gx = np.gradient(ndimage.gaussian_filter(occ.astype(float), 1.5))
    rows, cols = np.nonzero(occ)
    normal_rad = np.mod(np.arctan2(gy[rows, cols], gx[rows, cols]), np.pi)
    bins = np.minimum((normal_rad / (np.pi / ORIENTATION_BINS)).astype(int), ORIENTATION_BINS - 1)
    x = truth.origin_xy_m[0] + (cols + 0.5) * truth.resolution_m
    y = truth.origin_xy_m[1] + (rows + 0.5) * truth.resolution_m
    cells = dict(zip(zip(np.floor(x / resolution_m).astype(int).tolist(),
                         np.floor(y / resolution_m).astype(int).tolist()), bins.tolist()))
    return [(c, r, b) for (c, r), b in sorted(cells.items())]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", help="comma-separated case names (default: all)")
    args = ap.parse_args()
    wanted = set(args.cases.split(",")) if args.cases else None
    f1: dict[str, list[float]] = {"own": [], "truth": []}
    with tempfile.TemporaryDirectory() as work:
        for d in case_table(FULL, shared_data_dir()):
            if d.kind == "oxford" or missing_note(d) or (wanted is not None and d.name not in wanted):
                continue
            case = build_case(d, FULL, Path(work))
            for name in f1:
                mp = Mapper(case.resolution_m, "arc-carving", **case_params(case, "arc-carving"))
                mp.integrate_measurements(case.measurements)
                if name == "truth":
                    mp._backend.grid.set_reflector_cells(truth_reflector_cells(case.truth, case.resolution_m))
                layers = mp.layers()
                s = score_case(case, Grid(layers["occupancy"], layers["known"], mp.origin_xy_m, case.resolution_m))
                f1[name].append(s["f1"])
                print(f"{case.name:24s} {name:6s} occluders  R {s['recall']:.3f} P {s['precision']:.3f} "
                      f"F1 {s['f1']:.3f}", flush=True)
    for name, values in f1.items():
        if values:
            print(f"MEAN {name:6s} occluders  F1 {np.mean(values):.4f} over {len(values)} cases")


if __name__ == "__main__":
    main()
