"""`radarmap eval (MAP.yaml | trajectory.csv) --truth (SCENE.yaml | LOG | TRUTH.yaml)`: score a map
against ground truth (radarmap.eval.evaluate_map; definitions in docs/evaluation.md),
and its trajectory (the trajectory.csv beside it) against the truth's poses
(radarmap.eval.trajectory: ATE, KITTI drift, per-step error); with a scored
trajectory, the map again moved by that trajectory's rigid alignment (`aligned`).

Scores are restricted to cells within `--near` metres of the trajectory: the
map's own (npz metadata / overlays) when it has one, else the truth source's.
The last line printed is always one JSON object.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional

import typer

from radarmap.commands.timebase_options import scan_period_option, speed_option
from radarmap.errors import InputError


def _clean(v: Any) -> Any:
    """JSON has no NaN/inf: write null instead."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_clean(x) for x in v]
    return v


def _check_options(tol_m: float, near_m: float | None) -> None:
    if not tol_m >= 0:
        raise InputError(f"--tol: {tol_m}, expected a distance ≥ 0 in m")
    if near_m is not None and not near_m > 0:
        raise InputError(f"--near: {near_m}, expected a positive distance in m")


def trajectory_scores(est: Any, truth: Any, *, lengths_m: Any = None) -> dict[str, Any]:
    """{"trajectory_metrics": ATE / drift / RPE or None, "trajectory_note": why not}."""
    from radarmap.eval.trajectory import trajectory_metrics

    if est is None:
        return {"trajectory_metrics": None, "trajectory_note": "the map has no trajectory.csv beside it"}
    if truth.poses is None:
        return {"trajectory_metrics": None, "trajectory_note": f"the {truth.kind} truth has no timed poses"}
    return {"trajectory_metrics": trajectory_metrics(est, truth.poses, lengths_m), "trajectory_note": None}


ALIGNED_KEYS = ("recall", "precision", "f1", "holes", "hole_fraction")


def aligned_scores(grid: Any, truth_grid: Any, metrics: dict[str, Any], traj_xy_m: Any, traj_from: str,
                   tol_m: float, near_m: float | None) -> dict[str, Any]:
    """The map's wall scores in the truth's frame after the rigid alignment that
    the trajectory's ATE uses: the map of an estimated trajectory is consistent
    or not wherever its frame was anchored (docs/evaluation.md, "Aligned map scores")."""
    import numpy as np

    from radarmap.eval import evaluate_map
    from radarmap.eval.grid import moved_onto
    from radarmap.eval.trajectory import apply_se2

    yaw_rad, t_xy_m = math.radians(metrics["alignment_yaw_deg"]), metrics["alignment_xy_m"]
    moved = moved_onto(grid, truth_grid, yaw_rad, t_xy_m)
    xy = None if traj_xy_m is None else np.asarray(traj_xy_m, dtype=np.float64)
    if xy is not None and traj_from == "map":  # the truth's own trajectory is in its frame already
        zeros = np.zeros((len(xy), 1))
        xy = apply_se2(yaw_rad, np.asarray(t_xy_m), np.hstack([zeros, xy, zeros]))[:, 1:3]
    d = evaluate_map(moved, truth_grid, tol_m=tol_m, trajectory_xy_m=xy, near_m=near_m if xy is not None else None)
    scores = d.as_dict()
    return {**{k: scores[k] for k in ALIGNED_KEYS}, "alignment_yaw_deg": metrics["alignment_yaw_deg"],
            "alignment_xy_m": list(t_xy_m)}


def evaluate_files(map_path: Path, truth_spec: str, *, tol_m: float = 0.3, near_m: float | None = 8.0,
                   resolution_m: float | None = None, lengths_m: Any = None) -> dict[str, Any]:
    """Scores of one map file (or a trajectory.csv: trajectory metrics only) against a truth
    source, as a plain dict: the map scores flat, the trajectory metrics under "trajectory_metrics"."""
    from radarmap.eval import evaluate_map
    from radarmap.eval.truth_source import (
        load_truth,
        map_to_grid,
        map_trajectory_xy_m,
        poses_beside,
        read_map_file,
        trajectory_beside,
    )

    _check_options(tol_m, near_m)
    if Path(map_path).suffix.lower() == ".csv":
        from radarmap.trajectory_csv import read_trajectory_csv

        if not Path(map_path).is_file():
            raise InputError(f"{map_path}: trajectory file does not exist; expected a t,x,y,theta CSV")
        truth = load_truth(truth_spec, resolution_m=resolution_m, trajectory_only=True)
        out = {"map": None, "trajectory": str(map_path), "truth": str(truth_spec), "truth_kind": truth.kind}
        out.update(trajectory_scores(read_trajectory_csv(Path(map_path)), truth, lengths_m=lengths_m))
        return _clean(out)
    m = read_map_file(map_path)
    grid = map_to_grid(m)
    truth = load_truth(truth_spec, resolution_m=resolution_m or grid.resolution_m)
    traj = map_trajectory_xy_m(m)
    traj_from = "map"
    if traj is None:  # map.yaml: `radarmap map` writes the trajectory beside it
        traj = trajectory_beside(Path(map_path))
    if traj is None:
        traj, traj_from = truth.trajectory_xy_m, "truth"
    if traj is None:
        traj_from = "none"
    out: dict[str, Any] = {}
    if truth.grid is not None:
        scores = evaluate_map(grid, truth.grid, tol_m=tol_m, trajectory_xy_m=traj,
                              near_m=near_m if traj is not None else None)
        out.update(scores.as_dict())
    else:
        out["map_note"] = "the truth log has no laser scans: trajectory metrics only"
    out.update({"map": str(map_path), "truth": str(truth_spec), "truth_kind": truth.kind,
                "tol_m": tol_m, "near_m": near_m if traj is not None else None,
                "trajectory_from": traj_from})
    out.update(trajectory_scores(poses_beside(Path(map_path)), truth, lengths_m=lengths_m))
    if out.get("trajectory_metrics") and truth.grid is not None:
        out["aligned"] = aligned_scores(grid, truth.grid, out["trajectory_metrics"], traj, traj_from, tol_m, near_m)
    return _clean(out)


def _echo_summary(out: dict[str, Any], map_path: Path, truth: str, tol: float) -> None:
    def f(k, d=out):
        v = d.get(k)
        return "n/a" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))

    if "recall" in out:
        typer.echo(f"{map_path} vs {truth} ({out['truth_kind']}), tol {tol} m, "
                   f"near {out['near_m']} m of the {out['trajectory_from']} trajectory")
        typer.echo(f"  recall {f('recall')}  precision {f('precision')}  F1 {f('f1')}  "
                   f"holes {f('holes')} ({f('hole_fraction')})  coverage {f('coverage')}  "
                   f"AUC {f('auc')}  Chamfer {f('chamfer_m')} m")
    elif out.get("map_note"):
        typer.echo(f"{map_path} vs {truth} ({out['truth_kind']}): {out['map_note']}")
    tm = out.get("trajectory_metrics")
    if tm:
        typer.echo(f"  trajectory: ATE {f('ate_rms_m', tm)} m RMS (max {f('ate_max_m', tm)} m, "
                   f"{tm['poses']} poses)  drift {f('drift_pct', tm)} % and {f('drift_deg_per_100m', tm)} °/100 m "
                   f"over {tm['lengths_m']} m ({tm['lengths_rule']})  per step {f('rpe_trans_rms_m', tm)} m, "
                   f"{f('rpe_rot_rms_deg', tm)}° RMS")
        al = out.get("aligned")
        if al:
            typer.echo(f"  aligned by the trajectory's rigid fit ({al['alignment_yaw_deg']:.2f}°, "
                       f"{al['alignment_xy_m'][0]:.2f}, {al['alignment_xy_m'][1]:.2f} m): recall {f('recall', al)}  "
                       f"precision {f('precision', al)}  F1 {f('f1', al)}  holes {f('holes', al)}")
    elif out.get("trajectory_note"):
        typer.echo(f"  trajectory: not scored ({out['trajectory_note']})")


def register(app: typer.Typer) -> None:
    @app.command("eval")
    def _cmd(
        map_path: Path = typer.Argument(..., metavar="MAP.yaml",
                                        help="Map to score (map.yaml or .npz), or a trajectory.csv (trajectory metrics only)."),
        truth: str = typer.Option(..., "--truth", help="Scene YAML (or built-in thesis scene), a log (CARMEN, "
                                  "radarmap MCAP, Oxford, ... — its ground-truth poses), or truth map.yaml."),
        tol: float = typer.Option(0.3, "--tol", help="Distance (m) within which a wall counts as found."),
        near: float = typer.Option(8.0, "--near", help="Score only cells within this many metres of the trajectory."),
        resolution: Optional[float] = typer.Option(None, "--resolution", help="Truth grid resolution (m; default the map's)."),
        lengths: Optional[str] = typer.Option(None, "--drift-lengths", help="Sub-sequence lengths (m, comma-separated) "
                                              "for the drift; default KITTI's 100…800 m, or 10…80 % of a short path."),
        as_json: bool = typer.Option(False, "--json", help="Print only the JSON object."),
        speed: Optional[float] = speed_option(),
        scan_period: Optional[float] = scan_period_option(),
    ) -> None:
        """Score a map against ground truth: wall recall/precision/F1, holes, coverage, ROC-AUC, Chamfer; and its
        trajectory (trajectory.csv beside it): ATE, drift in % and °/100 m, per-step error; and the map's scores again
        after the trajectory's rigid alignment."""
        from radarmap.sources.timebase import timebase_options

        lengths_m = None
        if lengths is not None:
            try:
                lengths_m = [float(v) for v in lengths.split(",") if v.strip()]
            except ValueError:
                raise InputError(f"--drift-lengths: {lengths!r}, expected comma-separated distances in m") from None
        with timebase_options(speed_m_per_s=speed, scan_period_s=scan_period):
            out = evaluate_files(map_path, truth, tol_m=tol, near_m=near, resolution_m=resolution, lengths_m=lengths_m)
        if not as_json:
            _echo_summary(out, map_path, truth, tol)
        typer.echo(json.dumps(out, sort_keys=True))
