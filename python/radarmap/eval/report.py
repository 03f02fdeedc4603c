"""`radarmap report`: every mapping algorithm on every evaluation case, one table.

Cases
- the built-in thesis scenes (scenes/thesis/*.yaml), simulated; truth = the
  scene's walls (radarmap.eval.scene_truth);
- the CARMEN buildings (intel, aces, seattle, freiburg-101): simulated radar riding the corrected
  trajectory through the walls vectorised from the log's lidar map
  (radarmap.pipeline.carmen_scene), side-facing; truth = the lidar occupancy map;
- the Oxford Radar RobotCar scans (real radar, no truth): the two halves of
  the drive mapped separately and compared (radarmap.eval.consistency).

Subsampling, so that the whole report runs in minutes on two cores (all of it
is stated in report.md): the simulated sensor runs at `scene_rate_hz` /
`carmen_rate_hz` measurements per second instead of the scene's 50 Hz, the
simulated laser is dropped (no mapper uses it), CARMEN drives are cut to
`carmen_max_s` and Oxford to `oxford_scans` scans and 60 m.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from radarmap.errors import RadarmapError
from radarmap.eval.grid import Grid
from radarmap.eval.metrics import OCCUPIED_THRESH, distance_to_set_m, evaluate_map
from radarmap.measurement import Measurement

TOL_M = 0.3
NEAR_M = 8.0
RESOLUTION_M = 0.1
OXFORD_RESOLUTION_M = 0.25
OXFORD_MAX_RANGE_M = 60.0
# The Navtech profile is smooth, log-scaled power in [0, 1] on 4.4 cm bins: the
# IGEP defaults (4-bin sharpening, 3 × median threshold) find no target in it.
# A 32-bin (1.4 m) sharpening window and a fixed 0.05 threshold find ≈ 9 per azimuth.
OXFORD_PARAMS = {"sharpen_bins": 32, "threshold": 0.05, "r_max_m": OXFORD_MAX_RANGE_M}
# arc-carving reads the same profile through its log-power noise model: the
# 8-bit Navtech power is in 0.5 dB steps, so one unit of value/255 is 127.5 dB.
OXFORD_CARVING_PARAMS = {"profile_noise": "log-power", "profile_db_per_unit": 127.5}
CARMEN_LOGS = ("intel", "aces", "seattle", "freiburg-101")
# The done-when of the default mapper (issue "Maps a person would trust"):
# F1 ≥ min(thesis F1 + 0.15, 0.90) and holes ≤ 2 % of the truth walls on every
# scored case, mean F1 ≥ 0.80.
DEFAULT_F1_MARGIN = 0.15
DEFAULT_F1_CAP = 0.90
DEFAULT_MAX_HOLE_FRACTION = 0.02
DEFAULT_MEAN_F1 = 0.80


@dataclass(frozen=True)
class Budget:
    scene_rate_hz: float
    carmen_rate_hz: float
    carmen_max_s: float | None
    oxford_scans: int | None
    scenes: tuple[str, ...] | None = None  # None = all thesis scenes


# The thesis scenes simulate in well under a second at their own 50 measurements/s;
# the CARMEN scenes (≈1000 wall pieces) cost ≈2 ms per measurement, hence 10/s
# (the sensor runs at up to 256/s; at 2/s a wall is seen by two or three views,
# too few for any mapper that combines views).
FULL = Budget(scene_rate_hz=50.0, carmen_rate_hz=10.0, carmen_max_s=None, oxford_scans=None)
QUICK = Budget(scene_rate_hz=5.0, carmen_rate_hz=0.5, carmen_max_s=300.0, oxford_scans=4)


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


# -- inputs ------------------------------------------------------------------
@dataclass
class Case:
    name: str
    kind: str                                   # scene | carmen | oxford
    measurements: list[Measurement]
    truth: Grid | None = None
    trajectory_xy_m: np.ndarray | None = None
    masks: dict = field(default_factory=dict)   # behind_see_through, material masks, walls
    note: str = ""
    resolution_m: float = RESOLUTION_M
    params: dict = field(default_factory=dict)  # extra mapper params for the thesis/bayes algorithms
    carving_params: dict = field(default_factory=dict)  # extra params for arc-carving
    sim_s: float = 0.0


def shared_data_dir() -> Path:
    """../shared/data beside the repository, or $RADARMAP_SHARED_DATA."""
    env = os.environ.get("RADARMAP_SHARED_DATA")
    if env:
        return Path(env)
    return (Path(__file__).resolve().parents[3] / ".." / "shared" / "data").resolve()


def _simulate(scene: dict) -> list[Measurement]:
    from radarmap.sim import Simulator, load_scene

    sim = Simulator(load_scene(scene), seed=int(scene.get("seed", 1)))
    return [r for r in sim.run() if isinstance(r, Measurement)]


def _budgeted(scene: dict, rate_hz: float) -> dict:
    s = dict(scene)
    s["sensor"] = dict(s.get("sensor") or {})
    s["sensor"]["rate_hz"] = float(rate_hz)
    s.pop("laser", None)  # the reference scanner costs time and no mapper reads it
    return s


def scene_case(name: str, budget: Budget) -> Case:
    from radarmap.eval.scene_io import scene_as_dict
    from radarmap.eval.scene_truth import scene_truth

    d, _ = scene_as_dict(name)
    st = scene_truth(d, resolution_m=RESOLUTION_M)
    t0 = time.perf_counter()
    ms = _simulate(_budgeted(d, budget.scene_rate_hz))
    masks = {"walls": st.walls, "behind_see_through": st.behind_see_through,
             **{f"material:{k}": v for k, v in st.material_masks.items()}}
    return Case(name, "scene", ms, st.grid, st.trajectory[:, 1:3], masks,
                note=str(d.get("description", "")), sim_s=time.perf_counter() - t0)


def carmen_case(log: Path, budget: Budget, work_dir: Path) -> Case:
    from radarmap.eval.truth import lidar_truth_map
    from radarmap.pipeline.carmen_scene import carmen_scene

    grid = lidar_truth_map(log, resolution_m=RESOLUTION_M)
    scene = carmen_scene(log, grid=grid, rate_hz=budget.carmen_rate_hz, out_dir=work_dir / log.name.split(".")[0],
                         max_duration_s=budget.carmen_max_s)
    t0 = time.perf_counter()
    ms = _simulate(_budgeted(scene, budget.carmen_rate_hz))
    from radarmap.pipeline.carmen_scene import log_trajectory

    rows = log_trajectory(log)
    if budget.carmen_max_s is not None:
        rows = rows[rows[:, 0] <= budget.carmen_max_s]
    occ = grid.known & (grid.p >= OCCUPIED_THRESH)
    cut = f", first {budget.carmen_max_s:.0f} s" if budget.carmen_max_s else ""
    return Case(log.name.split(".")[0], "carmen", ms, grid, rows[:, 1:3], {"walls": occ},
                note=f"simulated radar, side-facing, on the corrected trajectory{cut}; truth = lidar map",
                sim_s=time.perf_counter() - t0)


def oxford_case(path: Path, budget: Budget) -> Case:
    from radarmap.sources import open_source

    n_bins = int(OXFORD_MAX_RANGE_M / 0.0438)
    ms = []
    for m in open_source(path).measurements():
        if isinstance(m, Measurement):
            ms.append(Measurement(m.seq, m.t_s, m.robot, m.mount, m.pan_rad, m.beamwidth_rad,
                                  np.asarray(m.range_m)[:n_bins], np.asarray(m.profile)[:n_bins]))
    if budget.oxford_scans is not None:
        ms = ms[: budget.oxford_scans * 400]
    return Case("oxford-radar", "oxford", ms, None, None, {}, resolution_m=OXFORD_RESOLUTION_M,
                params=dict(OXFORD_PARAMS), carving_params=dict(OXFORD_CARVING_PARAMS),
                note=f"real Navtech radar, {len(ms)} azimuths, profiles cut at {OXFORD_MAX_RANGE_M:.0f} m")


# -- mapping -------------------------------------------------------------------
def build_map(ms: list[Measurement], algorithm: str, params: dict, resolution_m: float) -> Grid:
    from radarmap.mapping import Mapper

    mp = Mapper(resolution_m, algorithm, **params)
    if ms:
        n_bins = {len(m.range_m) for m in ms}
        if len(n_bins) == 1:
            xyz = np.array([(*m.sensor_xy_m, m.mount.z_m) for m in ms])
            bearing = np.array([m.bearing_rad for m in ms])
            width = np.array([m.beamwidth_rad for m in ms])
            prof = np.stack([np.asarray(m.profile, dtype=np.float32) for m in ms])
            # One configuration and raw IF throughout: the raw path (arc-carving uses it).
            raw, config = None, ms[0].config
            if config is not None and all(m.raw_if is not None and m.config is config for m in ms):
                raw = np.stack([np.asarray(m.raw_if, dtype=np.int16) for m in ms])
            mp.integrate_batch(xyz, bearing, width, np.asarray(ms[0].range_m, dtype=np.float64), prof,
                               raw_if=raw, config=config if raw is not None else None)
        else:
            for m in ms:
                mp.integrate(m)
    layers = mp.layers()
    return Grid(layers["occupancy"], layers["known"], mp.origin_xy_m, resolution_m)


def case_params(case: Case, algorithm: str) -> dict:
    """The case's extra mapper parameters for one algorithm."""
    return dict(case.carving_params if algorithm == "arc-carving" else case.params)


def _fmt(v: Any, nd: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{v:.{nd}f}"


def score_case(case: Case, g: Grid) -> dict[str, Any]:
    """evaluate_map scores plus the thesis-specific counts."""
    from radarmap.eval.grid import resample_to

    s = evaluate_map(g, case.truth, tol_m=TOL_M, trajectory_xy_m=case.trajectory_xy_m, near_m=NEAR_M).as_dict()
    m = resample_to(g, case.truth)
    m_occ = m.known & (m.p >= OCCUPIED_THRESH)
    d_map = distance_to_set_m(m_occ, case.truth.resolution_m)
    from radarmap.eval.metrics import near_trajectory_mask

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


# -- report ---------------------------------------------------------------------
COLUMNS = [("recall", "recall"), ("precision", "precision"), ("f1", "F1"), ("holes", "holes"),
           ("hole_fraction", "hole frac"), ("coverage", "coverage"), ("auc", "AUC"), ("chamfer_m", "Chamfer m"),
           ("see_through_cells", "see-through cells"), ("cons_f1", "halves F1"),
           ("cons_agreement", "halves agree"), ("n_meas", "measurements"), ("map_s", "map s")]


def table_markdown(rows: list[dict]) -> str:
    head = "| case | algorithm | " + " | ".join(h for _, h in COLUMNS) + " |"
    sep = "|" + "---|" * (len(COLUMNS) + 2)
    lines = [head, sep]
    for r in rows:
        lines.append(f"| {r['case']} | {r['algorithm']} | " + " | ".join(
            _fmt(r.get(k), 2 if k == "map_s" else 3) for k, _ in COLUMNS) + " |")
    return "\n".join(lines)


def _get(rows, case, algo, key):
    for r in rows:
        if r["case"] == case and r["algorithm"] == algo:
            return r.get(key)
    return None


def default_claims(rows: list[dict]) -> list[str]:
    """The default mapper's claims against the thesis algorithm, from the table."""
    cases = sorted({r["case"] for r in rows if r.get("kind") in ("scene", "carmen")})
    pairs = [(c, _get(rows, c, "arc-carving", "f1"), _get(rows, c, "thesis", "f1"),
              _get(rows, c, "arc-carving", "hole_fraction")) for c in cases]
    pairs = [(c, a, t, h) for c, a, t, h in pairs if a is not None and t is not None]
    if not pairs:
        return []
    need = {c: min(t + DEFAULT_F1_MARGIN, DEFAULT_F1_CAP) for c, _, t, _ in pairs}
    met = [c for c, a, _, _ in pairs if a >= need[c] - 1e-9]
    detail = "; ".join(f"{c}: {a:.3f} vs thesis {t:.3f} (needs {need[c]:.3f})" for c, a, t, _ in pairs)
    holes_ok = [c for c, _, _, h in pairs if h is not None and math.isfinite(h) and h <= DEFAULT_MAX_HOLE_FRACTION]
    mean_f1 = float(np.mean([a for _, a, _, _ in pairs]))
    hole_detail = "; ".join(f"{c}: {100 * h:.1f} %" for c, _, _, h in pairs if h is not None and math.isfinite(h))
    return [
        f"- **The default mapper (arc-carving) beats the thesis by ≥ {DEFAULT_F1_MARGIN} wall F1 (or reaches "
        f"{DEFAULT_F1_CAP})** — {'holds' if len(met) == len(pairs) else 'does not hold'}: met on {len(met)} of "
        f"{len(pairs)} cases, above the thesis on {sum(a > t for _, a, t, _ in pairs)} ({detail}).",
        f"- **Its wall holes are at most {100 * DEFAULT_MAX_HOLE_FRACTION:.0f} % of the truth wall cells** — "
        f"{'holds' if len(holes_ok) == len(pairs) else 'does not hold'}: met on {len(holes_ok)} of {len(pairs)} "
        f"cases ({hole_detail}).",
        f"- **Its mean wall F1 over the cases is ≥ {DEFAULT_MEAN_F1}** — "
        f"{'holds' if mean_f1 >= DEFAULT_MEAN_F1 else 'does not hold'}: {mean_f1:.3f}.",
    ]


def claims_markdown(rows: list[dict]) -> str:
    """The thesis's claims, checked against the table's numbers."""
    out = default_claims(rows)
    scenes = sorted({r["case"] for r in rows if r.get("kind") in ("scene", "carmen")})
    # 1. normals + confidence limiting vs plain Bayes: fewer holes
    pairs = [(c, _get(rows, c, "thesis", "holes"), _get(rows, c, "bayes", "holes")) for c in scenes]
    pairs = [(c, a, b) for c, a, b in pairs if a is not None and b is not None]
    if pairs:
        fewer = sum(a < b for _, a, b in pairs)
        tot_a, tot_b = sum(a for _, a, _ in pairs), sum(b for _, _, b in pairs)
        verdict = "holds" if fewer > len(pairs) / 2 and tot_a < tot_b else (
            "partly holds" if fewer or tot_a < tot_b else "does not hold")
        detail = "; ".join(f"{c}: {a} vs {b}" for c, a, b in pairs)
        out.append(f"- **Normals and confidence limiting reduce wall holes compared with plain Bayes** — "
                   f"{verdict} here: the thesis algorithm has fewer holes in {fewer} of {len(pairs)} cases, "
                   f"{tot_a} vs {tot_b} hole cells in total (thesis vs bayes: {detail}).")
    # 2. sweeping vs stationary
    keys = ("holes", "recall", "auc", "coverage")
    hs = {a: {k: (_get(rows, "atrium-sweep", a, k), _get(rows, "atrium-stationary", a, k)) for k in keys}
          for a in ("thesis", "thesis-line", "bayes", "octomap")}
    hs = {a: v for a, v in hs.items() if v["holes"][0] is not None and v["holes"][1] is not None}
    if hs:
        t = hs.get("thesis") or next(iter(hs.values()))
        (hw, hs0) = t["holes"]
        if hw < hs0:
            verdict = "holds for the thesis algorithm"
        elif hw == hs0:
            verdict = (f"cannot be decided by holes for the thesis algorithm (both {hw}); sweeping "
                       f"{'raises' if (t['auc'][0] or 0) > (t['auc'][1] or 0) else 'does not raise'} its AUC "
                       f"({_fmt(t['auc'][0])} vs {_fmt(t['auc'][1])}) and coverage "
                       f"({_fmt(t['coverage'][0])} vs {_fmt(t['coverage'][1])})")
        else:
            verdict = "does not hold for the thesis algorithm"
        others = [a for a in hs if a not in ("thesis", "thesis-line")]
        worse = [a for a in others if hs[a]["holes"][0] > hs[a]["holes"][1]]
        detail = "; ".join(f"{a}: holes {v['holes'][0]} vs {v['holes'][1]}, recall {_fmt(v['recall'][0])} vs "
                           f"{_fmt(v['recall'][1])}, AUC {_fmt(v['auc'][0])} vs {_fmt(v['auc'][1])}"
                           for a, v in hs.items())
        tail = (f" Without confidence limiting ({', '.join(worse)}) sweeping *adds* holes: walls swept at "
                "grazing angles return nothing and are cleared." if worse else "")
        out.append(f"- **Sweeping the sensor (±70°) reduces holes compared with a stationary sensor** — "
                   f"{verdict} (atrium-sweep vs atrium-stationary: {detail}).{tail}")
    # 3. glass and see-through returns
    glass = []
    for c in scenes:
        g, b = _get(rows, c, "thesis", "recall_glass"), _get(rows, c, "thesis", "recall_brick")
        st = _get(rows, c, "thesis", "see_through_cells")
        if g is not None and isinstance(g, float) and math.isfinite(g):
            glass.append((c, g, b, st))
    if glass:
        detail = "; ".join(f"{c}: glass recall {_fmt(g)} vs brick {_fmt(b)}" for c, g, b, _ in glass)
        as_well = sum(b is not None and g >= 0.8 * b for _, g, b, _ in glass)
        out.append(f"- **Glass-filled doors are registered as well as brick walls** (6.4.1) — "
                   f"{'holds' if as_well > len(glass) / 2 else 'partly holds: glass is registered, but weaker than brick (as thesis 7.1 says)'}"
                   f" (thesis algorithm, wall cells found within the tolerance; {detail}).")
    st_rows = [(c, _get(rows, c, "thesis", "see_through_cells")) for c in scenes
               if (_get(rows, c, "thesis", "see_through_region_cells") or 0) > 0]
    st_rows = [(c, v) for c, v in st_rows if v is not None]
    if st_rows:
        n_with = sum(v > 0 for _, v in st_rows)
        out.append(f"- **Returns show through glass and closed doors** (6.4.1 F/D, 6.4.2 D, 6.4.3 E) — "
                   f"{'holds' if n_with else 'does not hold'}: occupied map cells (thesis algorithm) in the region "
                   f"the robot sees only through see-through walls: "
                   + "; ".join(f"{c}: {v}" for c, v in st_rows) + ".")
    return "\n".join(out) if out else "- no case ran, nothing to check."


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def run_report(out_dir: Path, *, quick: bool = False, budget: Budget | None = None,
               progress: bool = True, log: Callable[[str], None] | None = None) -> Path:
    """Runs every case and algorithm; writes out_dir/report.md and panels; returns report.md's path."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from radarmap.eval.consistency_case import oxford_rows
    from radarmap.eval.panels import draw_panel
    from radarmap.eval.scene_io import thesis_scene_names

    budget = budget or (QUICK if quick else FULL)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    work = out_dir / "work"
    work.mkdir(exist_ok=True)
    algos = algorithms()
    notes: list[str] = []
    data = shared_data_dir()
    builders: list[tuple[str, Callable[[], Case]]] = []
    for name in (budget.scenes or tuple(thesis_scene_names())):
        builders.append((name, lambda n=name: scene_case(n, budget)))
    for short in CARMEN_LOGS:
        log_path = data / "carmen" / f"{short}-corrected.log.gz"
        if log_path.is_file():
            builders.append((short, lambda p=log_path: carmen_case(p, budget, work)))
        else:
            notes.append(f"CARMEN {short}: {log_path} not found, skipped (set RADARMAP_SHARED_DATA).")
    ox = data / "oxford-radar-tiny"
    if ox.is_dir():
        builders.append(("oxford-radar", lambda: oxford_case(ox, budget)))
    else:
        notes.append(f"Oxford radar: {ox} not found, skipped (set RADARMAP_SHARED_DATA).")

    rows: list[dict] = []
    sections: list[str] = []
    t_start = time.perf_counter()
    console = Console(stderr=True)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, disable=not progress, transient=False) as bar:
        task = bar.add_task("report", total=len(builders) * (len(algos) + 1))
        for label, build in builders:
            bar.update(task, description=f"{label}: input")
            try:
                case = build()
            except (RadarmapError, ImportError, OSError) as exc:
                notes.append(f"{label}: skipped ({type(exc).__name__}: {exc}).")
                bar.advance(task, len(algos) + 1)
                continue
            bar.advance(task)
            if case.kind == "oxford":
                new_rows, section = oxford_rows(case, algos, out_dir, bar, task)
                rows += new_rows
                sections.append(section)
                continue
            maps = []
            for algo_label, algo, params in algos:
                bar.update(task, description=f"{label}: {algo_label}")
                t0 = time.perf_counter()
                g = build_map(case.measurements, algo, {**params, **case_params(case, algo)}, case.resolution_m)
                s = score_case(case, g)
                s.update(case=case.name, algorithm=algo_label, kind=case.kind, n_meas=len(case.measurements),
                         map_s=time.perf_counter() - t0)
                rows.append(s)
                maps.append((f"{algo_label}: F1 {_fmt(s['f1'], 2)}, holes {s['holes']}", g))
                bar.advance(task)
            png = draw_panel(out_dir / f"{case.name}.png", case.truth, maps,
                             title=f"{case.name} — map vs truth ({case.resolution_m} m cells, "
                                   f"scored within {NEAR_M:.0f} m of the trajectory, tol {TOL_M} m)",
                             trajectory_xy_m=case.trajectory_xy_m, truth_walls=case.masks.get("walls"))
            sections.append(f"### {case.name}\n\n{case.note}. {len(case.measurements)} measurements "
                            f"(simulated in {case.sim_s:.1f} s).\n\n![{case.name}]({png.name})\n")
    elapsed = time.perf_counter() - t_start
    md = [f"# Map quality report{' (quick)' if quick else ''}", "",
          f"Generated by `radarmap report{' --quick' if quick else ''}` in {elapsed:.0f} s. "
          f"Cells {RESOLUTION_M} m (Oxford {OXFORD_RESOLUTION_M} m); scores within {NEAR_M:.0f} m of the "
          f"trajectory, walls found within {TOL_M} m; occupied p ≥ 0.65, free p ≤ 0.196 "
          "(definitions: docs/evaluation.md).", "",
          "## Scores", "", table_markdown(rows), "",
          "## The thesis's claims, here", "", claims_markdown(rows), "",
          "## Subsampling", "",
          f"- thesis scenes: the sensor simulated at {budget.scene_rate_hz:g} measurements/s "
          "(the scenes' own rate is 50/s); the reference laser is not simulated.",
          f"- CARMEN buildings: {budget.carmen_rate_hz:g} measurements/s along the corrected poses"
          + (f", first {budget.carmen_max_s:.0f} s of each drive" if budget.carmen_max_s else ", whole drive") + ".",
          "- Oxford: " + (f"first {budget.oxford_scans} scans, " if budget.oxford_scans else "all scans, ")
          + f"profiles cut at {OXFORD_MAX_RANGE_M:.0f} m; mapper params {OXFORD_PARAMS}.", ""]
    if notes:
        md += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    md += ["## Cases", ""] + sections
    path = out_dir / "report.md"
    _write_text(out_dir / "scores.json", json.dumps([{k: (None if isinstance(v, float) and not math.isfinite(v)
                                                          else v) for k, v in r.items()} for r in rows], indent=1))
    _write_text(path, "\n".join(md) + "\n")
    import shutil

    shutil.rmtree(work, ignore_errors=True)
    return path
