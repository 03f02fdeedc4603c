"""Mapping a log: the pipeline behind `radarmap map` (and the demo and report).

`run_map` feeds every record of a source (anything whose `.measurements()`
yields Measurement and LaserScan records in time order) to one Mapper and writes
map.yaml, map.pgm, map.png, map.npz, config.yaml (the effective configuration,
usable again with --config) and trajectory.csv into an output directory.
`map_options` checks the command-line choices; `open_map_source` opens the log
with the requested pose track.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from radarmap.atomic import write_text
from radarmap.errors import InputError
from radarmap.mapping import ALGORITHMS, DEFAULT_ALGORITHM, Mapper
from radarmap.measurement import LaserScan, Measurement
from radarmap.sinks.mapfiles import write_map
from radarmap.trajectory_csv import write_trajectory_csv

MAX_TRAJECTORY_POINTS = 20000
MAX_BEAMS = 40
MAX_LASER_POINTS = 200000


def load_map_config(path: Path) -> dict[str, Any]:
    """A mapper config: {mapper: {algorithm, resolution_m, params}} (what
    config.yaml holds) or those keys at the top level."""
    from radarmap.yamlio import read_yaml

    doc = read_yaml(path)
    if isinstance(doc, dict) and isinstance(doc.get("mapper"), dict):
        doc = doc["mapper"]
    if not isinstance(doc, dict):
        raise InputError(f"{path}: {type(doc).__name__} is invalid (expected a mapping with algorithm, resolution_m, params)")
    allowed = {"algorithm", "resolution_m", "params"}
    for key in doc:
        if key not in allowed:
            raise InputError(f"{path}: mapper.{key}: unknown field (expected one of {', '.join(sorted(allowed))})")
    params = doc.get("params") or {}
    if not isinstance(params, dict):
        raise InputError(f"{path}: mapper.params: {type(params).__name__} is invalid (expected a mapping)")
    return {"algorithm": doc.get("algorithm"), "resolution_m": doc.get("resolution_m"), "params": dict(params)}


def laser_points_xy_m(rec: LaserScan) -> np.ndarray:
    """(n, 2) world positions of a scan's valid returns (finite, inside its range)."""
    r = np.asarray(rec.ranges_m, dtype=np.float64)
    a = rec.robot.theta_rad + rec.mount_yaw_rad + rec.angle_min_rad + rec.angle_increment_rad * np.arange(r.size)
    ok = np.isfinite(r) & (r > 0) & (r < rec.max_range_m)
    return np.stack([rec.robot.x_m + r[ok] * np.cos(a[ok]), rec.robot.y_m + r[ok] * np.sin(a[ok])], axis=1)


class _Overlays:
    """Trajectory, a few beams and laser points for the PNG, subsampled."""

    def __init__(self) -> None:
        self._traj: list[tuple[float, float, float, float]] = []  # t, x, y, θ of the rows added one by one
        self._traj_blocks: list[np.ndarray] = []  # every row before them, as (n, 4) blocks
        self.beams: list[tuple[float, float, float, float, float]] = []
        self.laser: list[np.ndarray] = []
        self.n_laser = 0
        self.n_meas = 0

    def add(self, rec: Measurement | LaserScan) -> None:
        if isinstance(rec, LaserScan):
            self.add_laser_points(laser_points_xy_m(rec))
            return
        r = rec.robot
        sx, sy = rec.sensor_xy_m
        peak = (lambda: float(np.asarray(rec.range_m)[int(np.argmax(rec.profile))])) if len(rec.profile) else None
        self.add_measurement(rec.t_s, r.x_m, r.y_m, r.theta_rad, sx, sy, rec.bearing_rad, rec.beamwidth_rad, peak)

    def add_measurement(self, t_s, x_m, y_m, theta_rad, sx, sy, bearing_rad, beamwidth_rad, peak) -> None:
        """One measurement's overlay values; `peak` gives the range at the profile's
        maximum (None or nan: an empty profile)."""
        self.n_meas += 1
        if math.isfinite(x_m) and math.isfinite(y_m):
            # Every pose into trajectory.csv (trajectory metrics score all of them); the map's
            # overlay gets at most MAX_TRAJECTORY_POINTS of them, evenly spread (as_dict).
            self._traj.append((t_s, x_m, y_m, theta_rad))
        if self.n_meas % 50 == 1 and len(self.beams) < 10 * MAX_BEAMS and peak is not None:
            rng = peak() if callable(peak) else peak
            if not (isinstance(rng, float) and math.isnan(rng)):
                self.beams.append((sx, sy, bearing_rad, beamwidth_rad, rng))

    def add_measurement_rows(self, rows: np.ndarray) -> None:
        """`add_measurement` of every row (t, x, y, θ, sx, sy, bearing, width, range at the
        peak; nan: an empty profile) at once, as tile-parallel parts hand them over."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, 9)
        n0, self.n_meas = self.n_meas, self.n_meas + len(rows)
        if self._traj:
            self._traj_blocks.append(np.asarray(self._traj, dtype=np.float64).reshape(-1, 4))
            self._traj = []
        self._traj_blocks.append(rows[np.isfinite(rows[:, 1]) & np.isfinite(rows[:, 2]), :4])
        beam = np.flatnonzero((np.arange(n0 + 1, self.n_meas + 1) % 50 == 1) & ~np.isnan(rows[:, 8]))
        room = max(0, 10 * MAX_BEAMS - len(self.beams))
        self.beams.extend(tuple(r) for r in rows[beam[:room]][:, 4:9].tolist())

    @property
    def trajectory_rows(self) -> np.ndarray:
        """(n, 4) t, x, y, θ of every measurement with a finite pose, in order."""
        blocks = [*self._traj_blocks, np.asarray(self._traj, dtype=np.float64).reshape(-1, 4)]
        return np.concatenate(blocks)

    def add_laser_points(self, pts: np.ndarray) -> None:
        if self.n_laser >= MAX_LASER_POINTS:
            return
        self.laser.append(pts)
        self.n_laser += len(pts)

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        traj = self.trajectory_rows
        if len(traj):
            xy = traj[:, 1:3]
            step = -(-len(xy) // MAX_TRAJECTORY_POINTS)
            d["trajectory_xy_m"] = np.vstack([xy[::step], xy[-1:]]) if step > 1 else xy
        if self.beams:
            step = max(1, len(self.beams) // MAX_BEAMS)
            d["beams"] = np.asarray(self.beams[::step])
        if self.laser:
            d["laser_xy_m"] = np.concatenate(self.laser)
        return d


def run_map(
    source: Any,
    outdir: Path,
    algorithm: str = DEFAULT_ALGORITHM,
    resolution_m: float = 0.05,
    params: dict[str, Any] | None = None,
    input_name: str = "",
    progress: bool = True,
    console: Any = None,
    poses: str = "truth",
    viewer: Any = None,
) -> dict[str, Any]:
    """Map every record of `source` (anything with .measurements()) and write
    the map files into `outdir`. Returns a summary dict. A `viewer`
    (radarmap.sinks.viewers.ViewerSink) is shown this mapper's map as it grows."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    console = console or Console(stderr=True)
    mapper = Mapper(resolution_m=resolution_m, algorithm=algorithm, **with_source_defaults(source, algorithm, params))
    overlays = _Overlays()
    total = None
    try:
        total = len(source)  # type: ignore[arg-type]
    except TypeError:
        total = (getattr(source, "metadata", None) or {}).get("measurements")
    t0 = time.perf_counter()
    n_records = 0
    with Progress(
        SpinnerColumn(), TextColumn("[bold]mapping[/]"), BarColumn(), TextColumn("{task.completed} records"),
        TimeElapsedColumn(), console=console, disable=not progress, transient=True,
    ) as bar:
        task = bar.add_task("map", total=total)
        for rec in source.measurements():
            n_records += 1
            if isinstance(rec, (Measurement, LaserScan)):
                overlays.add(rec)
                mapper.integrate(rec)
                if viewer is not None:
                    viewer.map(mapper)  # throttled by the viewer
            if n_records % 256 == 0:
                bar.update(task, completed=n_records)
        bar.update(task, completed=n_records)
    map_s = time.perf_counter() - t0
    if overlays.n_meas == 0:
        raise InputError(f"{input_name or 'input'}: no radar measurements in {n_records} records (expected range "
                         "profiles; a lidar-only log such as CARMEN needs `radarmap simulate LOG` first)")
    # --poses slam: the estimated trajectory, whole, into map.npz and trajectory.csv.
    est_rows = getattr(source, "trajectory_rows", lambda: None)()
    extra = {} if est_rows is None else {"trajectory_t_x_y_theta": est_rows}
    m = mapper.map(overlays={**overlays.as_dict(), **extra})
    if viewer is not None:
        viewer.map(m, final=True)
    outdir = Path(outdir)
    metadata = getattr(source, "map_metadata", dict)()
    paths = write_map_outputs(outdir, m, overlays, input_name=input_name, poses=poses, est_rows=est_rows,
                              metadata=metadata)
    st = mapper.stats
    h, w = m.shape
    return {
        "records": n_records,
        "measurements": overlays.n_meas,
        "integrated": st["integrated"],
        "skipped": {k: v for k, v in st["skipped"].items() if v},
        "cells_updated": st["cells_updated"],
        "shape": (h, w),
        "origin_xy_m": m.origin_xy_m,
        "known_cells": int(np.count_nonzero(m.known)),
        "seconds": map_s,
        "paths": paths,
        "slam": metadata.get("slam"),
    }


def write_map_outputs(outdir: Path, m: Any, overlays: _Overlays, input_name: str, poses: str,
                      est_rows: np.ndarray | None = None, metadata: dict | None = None,
                      png: bool = True) -> dict[str, Path]:
    """map.yaml/pgm/png/npz, config.yaml and trajectory.csv of a finished map (a MapData);
    `est_rows` / `metadata`: the estimated trajectory and summary of `--poses slam`;
    `png` False: map.png is the caller's (tile-parallel mapping draws it on a worker)."""
    paths = write_map(outdir, m, png=png)
    config = {
        "mapper": {"algorithm": m.algorithm, "resolution_m": m.resolution_m, "params": _plain(m.params)},
        "input": input_name,
        "poses": poses,
    }
    # The SLAM's summary (--poses slam): its submaps, matches, loop closures and gaps.
    config.update(_jsonable(metadata or {}))
    paths["config"] = write_text(outdir / "config.yaml", yaml.safe_dump(config, sort_keys=False))
    if est_rows is not None:
        paths["trajectory"] = write_trajectory_csv(est_rows, outdir / "trajectory.csv")
    elif len(traj := overlays.trajectory_rows):
        # Beside map.yaml so `radarmap eval map.yaml` scores near the same
        # trajectory as `radarmap eval map.npz` (which carries it inside).
        paths["trajectory"] = write_trajectory_csv(traj, outdir / "trajectory.csv")
    return paths


def _jsonable(v: Any) -> Any:
    """YAML-safe copy of nested dicts/lists (numpy → Python)."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v.item() if hasattr(v, "item") else v


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    """YAML-safe copy (numpy scalars → Python)."""
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in d.items()}


def with_source_defaults(source: Any, algorithm: str, params: dict[str, Any] | None) -> dict[str, Any]:
    """`params` over the source's own mapper defaults: a spinning radar's
    profiles are log power (its `profile_model`), which arc-carving must read
    through that noise model; the user's config wins where it sets a key."""
    params = dict(params or {})
    if algorithm != "arc-carving":
        return params
    model = (getattr(source, "metadata", None) or {}).get("profile_model") or {}
    return {**model, **params}


def map_options(algorithm: str | None, resolution_m: float | None, config: Path | None,
                arc: str | None) -> tuple[str, float, dict[str, Any]]:
    """(algorithm, resolution_m, params) from the options, falling back to the
    --config file and then the defaults; a bad choice raises InputError."""
    cfg = load_map_config(config) if config else {"algorithm": None, "resolution_m": None, "params": {}}
    algo = algorithm or cfg["algorithm"] or DEFAULT_ALGORITHM
    if algo not in ALGORITHMS:
        raise InputError(f"--algorithm: {algo!r} is invalid (expected one of {', '.join(ALGORITHMS)})")
    res = resolution_m if resolution_m is not None else cfg["resolution_m"]
    res = 0.05 if res is None else res
    if isinstance(res, bool) or not isinstance(res, (int, float)):
        raise InputError(f"resolution_m: {res!r} is invalid (expected a number of metres, 0.001 … 10)")
    params = dict(cfg["params"])
    if arc is not None:
        if arc not in ("exact", "line"):
            raise InputError(f"--arc: {arc!r} is invalid (expected one of exact, line)")
        if algo not in ("thesis", "bayes"):
            raise InputError(f"--arc: is invalid with --algorithm {algo} (expected thesis or bayes)")
        params["arc"] = arc
    return algo, float(res), params


MAP_POSES = ("truth", "odometry", "slam", "none")
"""--poses: the log's true poses, its dead-reckoned ones (radarmap MCAP logs), the SLAM's estimate (radarmap.slam:
odometry where the log has it, radar alone where it does not), or none: every scan in the sensor frame (the
spinning-radar sources, for sequences without usable poses)."""


def _open_slam(log: Path, options: dict[str, Any], kind: str | None) -> Any:
    """The log for --poses slam: with its odometry track where it has one (else the SLAM runs on radar alone)."""
    from radarmap.errors import LogError
    from radarmap.pipeline.slam_source import open_slam_source
    from radarmap.sources import open_source

    try:
        source = open_source(log, kind=kind, **options, poses="odometry")
    except (LogError, InputError, TypeError) as e:
        if "odometry" not in str(e) and "poses" not in str(e):
            raise
        source = open_source(log, kind=kind, **options)
    return open_slam_source(source, log)


def open_map_source(log: Path, poses: str = "truth", strict: bool = False, kind: str | None = None,
                    part: tuple[int, int] | None = None, whole_track: bool = False) -> Any:
    """The log as a source whose records carry the `poses` track. `strict`: refuse a
    log cut off mid-write instead of mapping what came before the cut. `kind`:
    force a reader where the layout is ambiguous. `part=(k, n)`: only
    `measurements_slice(k, n)` will be read (an MCAP source then reads only the
    chunks that part needs, and with `whole_track` every pose of the log)."""
    from radarmap.sources import open_source

    if poses not in MAP_POSES:
        raise InputError(f"--poses: {poses!r} is invalid (expected one of {', '.join(MAP_POSES)})")
    options: dict[str, Any] = {"strict": True} if strict else {}
    if poses == "slam":
        return _open_slam(log, options, kind)
    if poses != "truth":
        options["poses"] = poses
    if part is not None:
        options["part"] = part
    if whole_track:
        options["whole_track"] = True
    source = open_source(log, kind=kind, **options)
    src_kind = getattr(source, "kind", "unknown")
    # A source that ignores the option would map at its usual poses without a word: refuse instead.
    if poses == "odometry" and src_kind != "mcap":
        raise InputError(f"--poses: 'odometry' is invalid for {log} (expected a radarmap MCAP log; "
                         f"this is a {src_kind} source)")
    if poses == "none" and source.metadata.get("poses") != "none":
        raise InputError(f"--poses: 'none' is invalid for {log} (this {src_kind} source places its scans by its "
                         f"own poses; expected a Boreas, MulRan or RADIATE sequence)")
    return source
