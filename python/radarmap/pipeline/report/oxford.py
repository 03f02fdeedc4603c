"""Real radar without ground truth (Oxford): map the two halves of the drive
separately and compare them (radarmap.eval.metrics.consistency); picture the full map."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from radarmap.eval.metrics import consistency
from radarmap.pipeline.report.cases import Case
from radarmap.pipeline.report.scoring import TOL_M, build_map, case_params


def oxford_rows(case: Case, algos, out_dir: Path, progress: Any) -> tuple[list[dict[str, Any]], str]:
    """Table rows (halves F1 / agreement) and the report section of the Oxford case."""
    from radarmap.eval.panels import draw_panel

    ms = case.measurements
    t_mid = 0.5 * (ms[0].t_s + ms[-1].t_s)  # halves by time: two disjoint stretches of road
    first = [m for m in ms if m.t_s < t_mid]
    second = [m for m in ms if m.t_s >= t_mid]
    rows, full_maps, halves = [], [], None
    for label, algo, params in algos:
        progress.describe(f"{case.name}: {label}")
        t0 = time.perf_counter()
        p = {**params, **case_params(case, algo)}
        a = build_map(first, algo, p, case.resolution_m)
        b = build_map(second, algo, p, case.resolution_m)
        full = build_map(ms, algo, p, case.resolution_m)
        c = consistency(a, b, tol_m=TOL_M)
        rows.append({"case": case.name, "algorithm": label, "kind": "oxford", "n_meas": len(ms),
                     "cons_f1": c["f1"], "cons_agreement": c["agreement"], "cons_chamfer_m": c["chamfer_m"],
                     "cons_overlap": c["overlap"], "map_s": time.perf_counter() - t0})
        full_maps.append((f"{label}: halves F1 {c['f1']:.2f}, agree {c['agreement']:.2f}", full))
        if label == "arc-carving":
            halves = (a, b, full)
        progress.advance()
    png = draw_panel(out_dir / f"{case.name}.png", None, full_maps,
                     title=f"{case.name} — full maps (real radar, {case.resolution_m} m cells; no ground truth)")
    parts = [f"### {case.name}\n\n{case.note}; halves split at t = {t_mid:.2f} s "
             f"({len(first)} / {len(second)} azimuths). No ground truth: the table's *halves F1* / "
             f"*halves agree* compare the map of the first half with the map of the second half where both "
             f"know the cells (radarmap.eval.metrics.consistency, tol {TOL_M} m).\n\n![{case.name}]({png.name})\n"]
    if halves is not None:
        png2 = draw_panel(out_dir / f"{case.name}-halves.png", None,
                          [("arc-carving, first half", halves[0]), ("arc-carving, second half", halves[1]),
                           ("arc-carving, full drive", halves[2])],
                          title=f"{case.name} — the two halves mapped separately (arc-carving, the default)",
                          window=halves[2])
        parts.append(f"![{case.name} halves]({png2.name})\n")
    return rows, "\n".join(parts)
