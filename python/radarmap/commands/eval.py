"""`radarmap eval MAP.yaml --truth (SCENE.yaml | LOG | TRUTH.yaml)`: score a map
against ground truth (radarmap.eval.evaluate_map; definitions in docs/evaluation.md).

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
    return v


def evaluate_files(map_path: Path, truth_spec: str, *, tol_m: float = 0.3, near_m: float | None = 8.0,
                   resolution_m: float | None = None) -> dict[str, Any]:
    """Scores of one map file against a truth source, as a plain dict."""
    from radarmap.eval import evaluate_map
    from radarmap.eval.truth_source import load_truth, map_to_grid, map_trajectory_xy_m, read_map_file

    if not tol_m >= 0:
        raise InputError(f"--tol: {tol_m}, expected a distance ≥ 0 in m")
    if near_m is not None and not near_m > 0:
        raise InputError(f"--near: {near_m}, expected a positive distance in m")
    m = read_map_file(map_path)
    grid = map_to_grid(m)
    truth = load_truth(truth_spec, resolution_m=resolution_m or grid.resolution_m)
    from radarmap.eval.truth_source import trajectory_beside

    traj = map_trajectory_xy_m(m)
    traj_from = "map"
    if traj is None:  # map.yaml: `radarmap map` writes the trajectory beside it
        traj = trajectory_beside(Path(map_path))
    if traj is None:
        traj, traj_from = truth.trajectory_xy_m, "truth"
    if traj is None:
        traj_from = "none"
    scores = evaluate_map(grid, truth.grid, tol_m=tol_m, trajectory_xy_m=traj,
                          near_m=near_m if traj is not None else None)
    out = scores.as_dict()
    out.update({"map": str(map_path), "truth": str(truth_spec), "truth_kind": truth.kind,
                "tol_m": tol_m, "near_m": near_m if traj is not None else None,
                "trajectory_from": traj_from})
    return _clean(out)


def register(app: typer.Typer) -> None:
    @app.command("eval")
    def _cmd(
        map_path: Path = typer.Argument(..., metavar="MAP.yaml", help="Map to score (map.yaml or .npz)."),
        truth: str = typer.Option(..., "--truth", help="Scene YAML (or built-in thesis scene), CARMEN log, or truth map.yaml."),
        tol: float = typer.Option(0.3, "--tol", help="Distance (m) within which a wall counts as found."),
        near: float = typer.Option(8.0, "--near", help="Score only cells within this many metres of the trajectory."),
        resolution: Optional[float] = typer.Option(None, "--resolution", help="Truth grid resolution (m; default the map's)."),
        as_json: bool = typer.Option(False, "--json", help="Print only the JSON object."),
        speed: Optional[float] = speed_option(),
        scan_period: Optional[float] = scan_period_option(),
    ) -> None:
        """Score a map against ground truth: wall recall/precision/F1, holes, coverage, ROC-AUC, Chamfer."""
        from radarmap.sources.timebase import timebase_options

        with timebase_options(speed_m_per_s=speed, scan_period_s=scan_period):
            out = evaluate_files(map_path, truth, tol_m=tol, near_m=near, resolution_m=resolution)
        if not as_json:
            def f(k):
                v = out[k]
                return "n/a" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))

            typer.echo(f"{map_path} vs {truth} ({out['truth_kind']}), tol {tol} m, "
                       f"near {out['near_m']} m of the {out['trajectory_from']} trajectory")
            typer.echo(f"  recall {f('recall')}  precision {f('precision')}  F1 {f('f1')}  "
                       f"holes {f('holes')} ({f('hole_fraction')})  coverage {f('coverage')}  "
                       f"AUC {f('auc')}  Chamfer {f('chamfer_m')} m")
        typer.echo(json.dumps(out, sort_keys=True))
