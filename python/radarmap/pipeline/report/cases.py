"""The report's evaluation cases as data (`case_table`) and how each kind of
case becomes measurements plus truth (`build_case`).

- thesis scenes (scenes/thesis/*.yaml), simulated; truth = the scene's walls
  (radarmap.eval.scene_truth);
- CARMEN buildings: simulated radar riding the corrected trajectory through the
  walls vectorised from the log's lidar map (radarmap.pipeline.carmen_scene),
  side-facing; truth = the lidar occupancy map;
- the Oxford Radar RobotCar scans (real radar, no truth): see oxford.py.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from radarmap.eval.grid import Grid
from radarmap.eval.metrics import OCCUPIED_THRESH
from radarmap.measurement import Measurement
from radarmap.sources.navtech import NAVTECH_PROFILE_MODEL

RESOLUTION_M = 0.1
OXFORD_RESOLUTION_M = 0.25
OXFORD_MAX_RANGE_M = 60.0
OXFORD_BIN_M = 0.0438  # Navtech range bin
# The Navtech profile is smooth, log-scaled power in [0, 1] on 4.4 cm bins: the
# IGEP defaults (4-bin sharpening, 3 × median threshold) find no target in it.
# A 32-bin (1.4 m) sharpening window and a fixed 0.05 threshold find ≈ 9 per azimuth.
OXFORD_PARAMS = {"sharpen_bins": 32, "threshold": 0.05, "r_max_m": OXFORD_MAX_RANGE_M}
# arc-carving reads the same profile through the Navtech sources' log-power noise model.
OXFORD_CARVING_PARAMS = dict(NAVTECH_PROFILE_MODEL)
CARMEN_LOGS = ("intel", "aces", "seattle", "freiburg-101")
OXFORD_DIR = "oxford-radar-tiny"
# Scenes that repeat another scene's drive with a sweeping sensor (the sweeping claim).
SWEPT_TWIN_OF = {"atrium-sweep": "atrium-stationary"}


@dataclass(frozen=True)
class Budget:
    scene_rate_hz: float
    carmen_rate_hz: float
    carmen_max_s: float | None
    oxford_scans: int | None
    scenes: tuple[str, ...] | None = None  # None = all thesis scenes
    carmen: tuple[str, ...] | None = None  # None = all CARMEN_LOGS
    carmen_mount_yaw_deg: float = 90.0  # the CARMEN drives' sensor: side-facing (0 = facing forward)


# The thesis scenes simulate in well under a second at their own 50 measurements/s;
# the CARMEN scenes (≈1000 wall pieces) cost ≈2 ms per measurement, hence 10/s
# (the sensor runs at up to 256/s; at 2/s a wall is seen by two or three views,
# too few for any mapper that combines views).
FULL = Budget(scene_rate_hz=50.0, carmen_rate_hz=10.0, carmen_max_s=None, oxford_scans=None)
QUICK = Budget(scene_rate_hz=5.0, carmen_rate_hz=0.5, carmen_max_s=300.0, oxford_scans=4)


@dataclass(frozen=True)
class CaseDef:
    """One row of the case table: what to run, not yet run."""

    name: str
    kind: str                         # scene | carmen | oxford
    path: Path | None = None          # the log or data folder (carmen, oxford); None for thesis scenes
    swept_twin_of: str | None = None  # the stationary case this one repeats with a sweeping sensor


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
    return (Path(__file__).resolve().parents[4] / ".." / "shared" / "data").resolve()


def case_table(budget: Budget, data: Path) -> list[CaseDef]:
    """Every case the budget asks for, in report order (data files may be missing)."""
    from radarmap.scenes import thesis_scene_names

    defs = [CaseDef(n, "scene", swept_twin_of=SWEPT_TWIN_OF.get(n))
            for n in (budget.scenes if budget.scenes is not None else tuple(thesis_scene_names()))]
    defs += [CaseDef(short, "carmen", data / "carmen" / f"{short}-corrected.log.gz")
             for short in (budget.carmen if budget.carmen is not None else CARMEN_LOGS)]
    defs.append(CaseDef("oxford-radar", "oxford", data / OXFORD_DIR))
    return defs


def missing_note(d: CaseDef) -> str | None:
    """Why a case cannot run here (its data is not on this machine), or None."""
    if d.kind == "carmen" and not d.path.is_file():
        return f"CARMEN {d.name}: {d.path} not found, skipped (set RADARMAP_SHARED_DATA)."
    if d.kind == "oxford" and not d.path.is_dir():
        return f"Oxford radar: {d.path} not found, skipped (set RADARMAP_SHARED_DATA)."
    return None


def build_case(d: CaseDef, budget: Budget, work_dir: Path) -> Case:
    if d.kind == "scene":
        return scene_case(d.name, budget)
    if d.kind == "carmen":
        return carmen_case(d.path, budget, work_dir)
    return oxford_case(d.path, budget)


def _simulate(scene: dict, base_dir: Path | None = None) -> list[Measurement]:
    """The measurements of a scene dict (seed 1 unless it names one)."""
    import yaml

    from radarmap.sim import Simulator, load_scene_text

    sim = Simulator(load_scene_text(yaml.safe_dump(scene, sort_keys=False), base_dir), seed=int(scene.get("seed", 1)))
    return [r for r in sim.run() if isinstance(r, Measurement)]


def _budgeted(scene: dict, rate_hz: float) -> dict:
    s = dict(scene)
    s["sensor"] = dict(s.get("sensor") or {})
    s["sensor"]["rate_hz"] = float(rate_hz)
    s.pop("laser", None)  # the reference scanner costs time and no mapper reads it
    return s


def scene_case(name: str, budget: Budget) -> Case:
    import yaml

    from radarmap.eval.scene_truth import scene_truth
    from radarmap.scenes import thesis_scene_path

    path = thesis_scene_path(name)
    d = yaml.safe_load(path.read_text())
    st = scene_truth(path, resolution_m=RESOLUTION_M)
    t0 = time.perf_counter()
    ms = _simulate(_budgeted(d, budget.scene_rate_hz), path.parent)
    masks = {"walls": st.walls, "behind_see_through": st.behind_see_through,
             **{f"material:{k}": v for k, v in st.material_masks.items()}}
    return Case(name, "scene", ms, st.grid, st.trajectory[:, 1:3], masks,
                note=str(d.get("description", "")), sim_s=time.perf_counter() - t0)


def carmen_case(log: Path, budget: Budget, work_dir: Path) -> Case:
    """A CARMEN building's corrected drive with the simulated radar, side-facing;
    truth = the lidar map."""
    from radarmap.eval.truth import lidar_truth_map
    from radarmap.pipeline.carmen_scene import log_trajectory

    grid = lidar_truth_map(log, resolution_m=RESOLUTION_M)
    ms, sim_s = carmen_drive(log, grid, budget, work_dir, None)
    rows = log_trajectory(log)
    if budget.carmen_max_s is not None:
        rows = rows[rows[:, 0] <= budget.carmen_max_s]
    occ = grid.known & (grid.p >= OCCUPIED_THRESH)
    return Case(log.name.split(".")[0], "carmen", ms, grid, rows[:, 1:3], {"walls": occ},
                note=_carmen_note(budget, None), sim_s=sim_s)


def swept_carmen_case(case: Case, log: Path, budget: Budget, work_dir: Path, sweep_deg: float) -> Case:
    """`case` (a `carmen_case` of `log`) driven again with the sensor sweeping
    ±`sweep_deg` about side-facing: the same truth, masks and trajectory."""
    ms, sim_s = carmen_drive(log, case.truth, budget, work_dir, sweep_deg)
    return replace(case, measurements=ms, note=_carmen_note(budget, sweep_deg), sim_s=sim_s)


def carmen_drive(log: Path, grid: Grid, budget: Budget, work_dir: Path,
                 sweep_deg: float | None) -> tuple[list[Measurement], float]:
    """The simulated radar's measurements along the log's corrected drive through
    the walls of `grid`, and the seconds the simulation took."""
    from radarmap.pipeline.carmen_scene import carmen_scene

    stem = log.name.split(".")[0] + (f"-sweep{sweep_deg:g}" if sweep_deg else "")
    scene = carmen_scene(log, grid=grid, rate_hz=budget.carmen_rate_hz, out_dir=work_dir / stem,
                         max_duration_s=budget.carmen_max_s, sweep_deg=sweep_deg,
                         mount_yaw_deg=budget.carmen_mount_yaw_deg)
    t0 = time.perf_counter()
    ms = _simulate(_budgeted(scene, budget.carmen_rate_hz))
    return ms, time.perf_counter() - t0


def _carmen_note(budget: Budget, sweep_deg: float | None) -> str:
    facing = "side-facing" if budget.carmen_mount_yaw_deg == 90.0 else f"mounted at {budget.carmen_mount_yaw_deg:g}°"
    how = f"{facing}, sweeping ±{sweep_deg:g}°" if sweep_deg else facing
    cut = f", first {budget.carmen_max_s:.0f} s" if budget.carmen_max_s else ""
    return f"simulated radar, {how}, on the corrected trajectory{cut}; truth = lidar map"


def oxford_case(path: Path, budget: Budget) -> Case:
    from radarmap.sources import open_source

    n_bins = int(OXFORD_MAX_RANGE_M / OXFORD_BIN_M)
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
