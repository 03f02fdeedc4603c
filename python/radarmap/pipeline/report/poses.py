"""The report's poses section (radar SLAM, docs/slam.md): a CARMEN building's
simulated drive — the map table's, but with the sensor sweeping ±`SWEEP_DEG`
about side-facing, as the Lambda on its pan servo is used for SLAM — mapped by
the default algorithm on three trajectories, side by side: the corrected poses
(truth), simulated wheel odometry (the `indoor` profile of radarmap.sim,
rate-independent) and `--poses slam`
(radarmap.slam.lambda_slam on the radar and that odometry) — with each
trajectory's absolute trajectory error and each map's wall F1, scored in the
log's frame without alignment (a map is used where it was built) and again
moved by the trajectory's rigid alignment, the ATE's (`f1_aligned`)."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.atomic import write_text
from radarmap.mapping.mapper import DEFAULT_ALGORITHM
from radarmap.measurement import reposed
from radarmap.pipeline.report.cases import Budget, Case, swept_carmen_case

POSES_CASES = ("intel", "aces")
"""The CARMEN buildings mapped on odometry and SLAM poses too (the issue's two)."""
ODOMETRY_PROFILE = "indoor"
ODOMETRY_SEED = 1
SWEEP_DEG = 70.0
"""The drive's sweep (±deg about side-facing): a fixed side-facing beam sees one
wall line per corridor, which a loop match slides along (docs/slam.md)."""


def _trajectories(case: Case) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, Any]]:
    """Truth rows (n, 4) t, x, y, θ and the poses (n, 3) of each trajectory; the SLAM's summary."""
    from radarmap.pipeline.carmen_scene import simulated_odometry
    from radarmap.slam.lambda_slam import run_slam

    ms = case.measurements
    truth = np.array([[m.t_s, m.robot.x_m, m.robot.y_m, m.robot.theta_rad] for m in ms], dtype=np.float64)
    odo = simulated_odometry(truth, ODOMETRY_PROFILE, seed=ODOMETRY_SEED)[:, 1:4]
    t0 = time.perf_counter()
    slam = run_slam(ms, odo)
    info = {**slam.summary(), "slam_s": time.perf_counter() - t0}
    return truth, {"truth": truth[:, 1:4], "odometry": odo, "slam": np.asarray(slam.poses)}, info


def _figures(case: Case, truth: np.ndarray, trajs: dict[str, np.ndarray],
             progress: Any) -> tuple[list[dict[str, Any]], list[tuple[str, Any]]]:
    """Per trajectory: its ATE and its map's scores; the (label, map) panels."""
    from radarmap.eval.grid import moved_onto
    from radarmap.eval.trajectory import absolute_trajectory_error
    from radarmap.pipeline.report.markdown import fmt
    from radarmap.pipeline.report.scoring import build_map, case_params, score_case

    rows, maps = [], []
    for label, poses in trajs.items():
        progress.describe(f"{case.name}: map on {label} poses")
        ate = absolute_trajectory_error(np.column_stack([truth[:, 0], poses]), truth)
        g = build_map(reposed(case.measurements, poses), DEFAULT_ALGORITHM, case_params(case, DEFAULT_ALGORITHM),
                      case.resolution_m)
        s = score_case(case, g)
        # The same map moved by the trajectory's rigid alignment (the ATE's): its consistency, wherever it is anchored.
        moved = moved_onto(g, case.truth, math.radians(ate["alignment_yaw_deg"]), ate["alignment_xy_m"])
        rows.append({"poses": label, "ate_rms_m": ate["ate_rms_m"], "ate_max_m": ate["ate_max_m"],
                     "recall": s["recall"], "precision": s["precision"], "f1": s["f1"], "holes": s["holes"],
                     "f1_aligned": score_case(case, moved)["f1"]})
        maps.append((f"{label} poses: ATE {ate['ate_rms_m']:.2f} m, F1 {fmt(s['f1'], 2)} "
                     f"({fmt(rows[-1]['f1_aligned'], 2)} aligned)", g))
    return rows, maps


def _choice(info: dict[str, Any]) -> str:
    """The SLAM's choice among its runs, as a clause ('' when it ran once)."""
    from radarmap.slam.lambda_slam import kept_run

    checks = info.get("cross_check") or []
    if not checks:
        return ""
    shares = " / ".join(f"{c['agreement']:.3f}" for c in checks)
    return (f"; of its {len(checks)} runs (the defaults and each alternative setting) it kept the one whose passes "
            f"agree best, {kept_run(checks)} (agreement {shares})")


def poses_section(table_case: Case, log: Path, budget: Budget, work_dir: Path, out_dir: Path, progress: Any) -> str:
    """Markdown of the building's swept drive (`table_case`, the map table's
    case of `log`, driven again sweeping) on three trajectories and their maps;
    writes its panel and `<case>-poses.json`."""
    from radarmap.eval.panels import draw_panel
    from radarmap.pipeline.report.markdown import fmt

    progress.describe(f"{table_case.name}: swept drive for slam")
    case = swept_carmen_case(table_case, log, budget, work_dir, SWEEP_DEG)
    progress.describe(f"{case.name}: slam")
    truth, trajs, info = _trajectories(case)
    rows, maps = _figures(case, truth, trajs, progress)
    png = draw_panel(out_dir / f"{case.name}-poses.png", case.truth, maps,
                     title=f"{case.name} — {DEFAULT_ALGORITHM} on truth, odometry ({ODOMETRY_PROFILE}) and slam poses",
                     trajectory_xy_m=case.trajectory_xy_m, truth_walls=case.masks.get("walls"))
    write_text(out_dir / f"{case.name}-poses.json",
               json.dumps({"case": case.name, "odometry": ODOMETRY_PROFILE, "rows": rows,
                           "slam": {k: v for k, v in info.items() if k != "params"}}, indent=1, default=float))
    lines = [f"#### {case.name}: truth, odometry and slam poses", "",
             f"The map table's drive with the sensor sweeping ±{SWEEP_DEG:g}° about side-facing. "
             f"Simulated wheel odometry (`{ODOMETRY_PROFILE}` profile, seed {ODOMETRY_SEED}) along the drive; "
             f"`--poses slam` on the radar and that odometry took {info['slam_s']:.0f} s "
             f"({info.get('loops_accepted', 0)} loop closures accepted, {info.get('loops_rejected_by_kernel', 0)} rejected "
             f"by the robust kernel){_choice(info)}. Maps by {DEFAULT_ALGORITHM}, scored in the log's frame (no alignment), and "
             "again moved by the trajectory's rigid 2-D alignment, the one its ATE is measured after "
             "(F1 aligned: the map's consistency wherever its frame was anchored; docs/slam.md).", "",
             "| poses | ATE RMS (m) | ATE max (m) | wall R | P | F1 | holes | F1 aligned |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['poses']} | {r['ate_rms_m']:.2f} | {r['ate_max_m']:.2f} | {fmt(r['recall'])} | "
              f"{fmt(r['precision'])} | {fmt(r['f1'])} | {r['holes']} | {fmt(r['f1_aligned'])} |" for r in rows]
    return "\n".join(lines) + f"\n\n![{case.name} poses]({png.name})\n"
