"""Mapping a case with each algorithm and scoring the map against the case's truth."""

from __future__ import annotations

from typing import Any

import numpy as np

from radarmap.eval.grid import Grid
from radarmap.eval.metrics import OCCUPIED_THRESH, distance_to_set_m, evaluate_map
from radarmap.measurement import Measurement
from radarmap.pipeline.report.cases import Case

TOL_M = 0.3
NEAR_M = 8.0


def algorithms() -> list[tuple[str, str, dict]]:
    """(label, Mapper algorithm, params): arc-carving (the default), thesis with
    exact and with line arcs, bayes, and octomap when pyoctomap is installed."""
    algos = [("arc-carving", "arc-carving", {}), ("thesis", "thesis", {"arc": "exact"}),
             ("thesis-line", "thesis", {"arc": "line"}), ("bayes", "bayes", {})]
    try:
        import pyoctomap  # noqa: F401

        algos.append(("octomap", "octomap", {}))
    except ImportError:
        pass
    return algos


def build_map(ms: list[Measurement], algorithm: str, params: dict, resolution_m: float) -> Grid:
    from radarmap.mapping import Mapper

    mp = Mapper(resolution_m, algorithm, **params)
    mp.integrate_measurements(ms)
    layers = mp.layers()
    return Grid(layers["occupancy"], layers["known"], mp.origin_xy_m, resolution_m)


def case_params(case: Case, algorithm: str) -> dict:
    """The case's extra mapper parameters for one algorithm."""
    return dict(case.carving_params if algorithm == "arc-carving" else case.params)


def score_case(case: Case, g: Grid) -> dict[str, Any]:
    """evaluate_map scores plus the thesis-specific counts."""
    from radarmap.eval.grid import resample_to
    from radarmap.eval.metrics import near_trajectory_mask

    s = evaluate_map(g, case.truth, tol_m=TOL_M, trajectory_xy_m=case.trajectory_xy_m, near_m=NEAR_M).as_dict()
    m = resample_to(g, case.truth)
    m_occ = m.known & (m.p >= OCCUPIED_THRESH)
    d_map = distance_to_set_m(m_occ, case.truth.resolution_m)
    near = near_trajectory_mask(case.truth, case.trajectory_xy_m, NEAR_M)
    for key, mask in case.masks.items():
        if key.startswith("material:"):
            sel = mask & near
            s[f"recall_{key[9:]}"] = float((d_map[sel] <= TOL_M + 1e-9).mean()) if sel.any() else float("nan")
    if "behind_see_through" in case.masks:
        # map-occupied cells where only a see-through wall (glass, wooden door) let the radar look
        s["see_through_cells"] = int((m_occ & case.masks["behind_see_through"]).sum())
        s["see_through_region_cells"] = int(case.masks["behind_see_through"].sum())
    return s


def visible_recall(case: Case) -> float:
    """The case's line-of-sight recall (radarmap.eval.visibility): rays across
    ±1 beamwidth of every measurement (twice the half-power half-width: strong
    walls are detected on the beam's flanks), out to the range axis's end,
    through the case's see-through materials."""
    from radarmap.eval.metrics import near_trajectory_mask
    from radarmap.eval.scene_truth import SEE_THROUGH_BUILTIN
    from radarmap.eval.visibility import line_of_sight_recall

    ms = case.measurements
    if not ms:
        return float("nan")
    see = np.zeros(case.truth.shape, dtype=bool)
    for key, mask in case.masks.items():
        if key.startswith("material:") and key[9:] in SEE_THROUGH_BUILTIN:
            see |= mask
    region = near_trajectory_mask(case.truth, case.trajectory_xy_m, NEAR_M)
    return line_of_sight_recall(case.truth, region, np.array([m.sensor_xy_m for m in ms]),
                                np.array([m.bearing_rad for m in ms]), float(ms[0].beamwidth_rad),
                                float(ms[0].range_m[-1]), TOL_M, see)


def map_and_score(case: Case, algos: list[tuple[str, str, dict]], progress: Any) -> tuple[list[dict], list]:
    """Table rows and (panel label, map) pairs of every algorithm on a case with truth."""
    import time

    from radarmap.pipeline.report.markdown import fmt

    rows, maps = [], []
    visible = visible_recall(case)
    for algo_label, algo, params in algos:
        progress.describe(f"{case.name}: {algo_label}")
        t0 = time.perf_counter()
        g = build_map(case.measurements, algo, {**params, **case_params(case, algo)}, case.resolution_m)
        s = score_case(case, g)
        s.update(case=case.name, algorithm=algo_label, kind=case.kind, n_meas=len(case.measurements),
                 map_s=time.perf_counter() - t0, visible_recall=visible)
        rows.append(s)
        maps.append((f"{algo_label}: F1 {fmt(s['f1'], 2)}, holes {s['holes']}", g))
        progress.advance()
    return rows, maps
