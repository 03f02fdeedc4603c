"""`radarmap simulate SCENE -o run.mcap`: simulate a scene and record it as an MCAP log.

SCENE is a scene file (SPEC §4) or a built-in name (e.g. `indoor`). The log is
written to `OUT.partial` and renamed to OUT when complete, so OUT is either a
whole log or absent; a failed run removes the partial file. (A killed run
leaves OUT.partial, which is still a readable log up to its last chunk — see
docs/logs.md.)
"""

from __future__ import annotations

import heapq
import math
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Optional

import typer

from radarmap.errors import InputError, SceneError


@dataclass
class SimInput:
    """What `simulate` runs: anything with run(duration_s) yielding records in
    time order, plus .config, .scene_name and .rate_hz."""

    simulator: Any
    scene_yaml: str
    name: str
    seed: int
    # Records of the input log kept in the output (a CARMEN log's own laser scans).
    log_records: list = field(default_factory=list)

    def records(self, duration_s: float | None):
        """The simulator's records merged in time order with the log's own."""
        own = [r for r in self.log_records if duration_s is None or r.t_s <= duration_s]
        return heapq.merge(self.simulator.run(duration_s), own, key=lambda r: r.t_s)


def load_sensor_config(path: Path):
    """A sensor config override: YAML with the SensorConfig fields at the top
    level, under `config:`, or under `sensor: {config: ...}` like a scene."""

    from radarmap import SensorConfig
    from radarmap.yamlio import read_yaml

    doc = read_yaml(path)
    prefix = ""
    if isinstance(doc, dict) and isinstance(doc.get("sensor"), dict) and "config" in doc["sensor"]:
        doc, prefix = doc["sensor"]["config"], "sensor.config."
    elif isinstance(doc, dict) and isinstance(doc.get("config"), dict):
        doc, prefix = doc["config"], "config."
    if not isinstance(doc, dict):
        raise InputError(f"{path}: {type(doc).__name__} is invalid (expected a mapping of sensor config fields)")
    known = set(SensorConfig().to_dict())
    for key in doc:
        if key not in known:
            raise InputError(f"{path}: {prefix}{key}: unknown field (expected one of {', '.join(sorted(known))})")
    try:
        return SensorConfig(**doc)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{path}: {prefix}{exc}") from None


CARMEN_SUFFIXES = (".log", ".log.gz", ".clf", ".clf.gz")


def _mount_overrides(scene_dict: dict, sweep_deg: float | None, mount_yaw_deg: float | None) -> dict:
    """The scene with the radar's mount yaw and sweep amplitude replaced (degrees)."""
    sensor = dict(scene_dict.get("sensor") or {})
    if mount_yaw_deg is not None:
        if not math.isfinite(mount_yaw_deg):
            raise InputError(f"--mount-yaw: {mount_yaw_deg} is invalid (expected a finite angle in degrees)")
        sensor["mount"] = {**(sensor.get("mount") or {}), "yaw_deg": float(mount_yaw_deg)}
    if sweep_deg is not None:
        if not 0.0 <= sweep_deg <= 180.0:
            raise InputError(f"--sweep: {sweep_deg} is invalid (expected an amplitude in 0…180 degrees)")
        if sweep_deg == 0:
            sensor.pop("sweep", None)
        else:
            from radarmap.eval.carmen_sim import DEFAULT_SWEEP_PERIOD_S

            sensor["sweep"] = {"period_s": DEFAULT_SWEEP_PERIOD_S, **(sensor.get("sweep") or {}),
                               "amplitude_deg": float(sweep_deg)}
    return {**scene_dict, "sensor": sensor}


def _carmen_input(path: Path, sweep_deg: float | None, mount_yaw_deg: float | None) -> tuple[dict, list]:
    """Scene dict for the radar riding a CARMEN log's corrected trajectory through
    the walls of its lidar map, and the log's own laser scans on the same clock."""
    from radarmap.eval.carmen_sim import carmen_scene
    from radarmap.measurement import LaserScan
    from radarmap.sources import open_source

    scene = carmen_scene(path, sweep_deg=sweep_deg or None,
                         mount_yaw_deg=90.0 if mount_yaw_deg is None else float(mount_yaw_deg))
    scene.pop("laser", None)  # the log's real scans replace a simulated scanner
    scans = [r for r in open_source(path).measurements() if isinstance(r, LaserScan)]
    # carmen_scene's trajectory starts at t = 0 at the first corrected pose.
    t_first = scans[0].t_s if scans else 0.0
    scans = [replace(s, t_s=s.t_s - t_first) for s in scans]
    return scene, scans


def open_input(spec: str, config=None, seed: Optional[int] = None, *,
               sweep_deg: float | None = None, mount_yaw_deg: float | None = None) -> SimInput:
    """The one place that turns the SCENE argument into a simulator: a scene
    file, a built-in name, or a CARMEN log (the radar rides its real corrected
    trajectory through walls taken from its lidar map). `sweep_deg` and
    `mount_yaw_deg` override the radar's sweep amplitude and mount yaw."""
    import yaml

    from radarmap import sim as sim_mod

    path = Path(spec)
    log_records: list = []
    if path.exists() and path.name.endswith(CARMEN_SUFFIXES):
        scene_dict, log_records = _carmen_input(path, sweep_deg, mount_yaw_deg)
        text = yaml.safe_dump(scene_dict, sort_keys=False)
        scene = sim_mod.load_scene(scene_dict)
        name = path.name.split(".")[0]
    else:
        if path.exists():
            text = path.read_text()
        elif path.suffix in (".yaml", ".yml") or os.sep in spec:
            raise SceneError(f"{spec}: no such scene file")
        else:
            try:
                text = sim_mod.builtin_scene_yaml(spec)
            except (KeyError, ValueError, SceneError) as exc:
                raise SceneError(f"{spec}: neither a scene file nor a built-in scene ({exc})") from None
        # Relative trajectory files stay relative to the scene's folder.
        base = path.parent if path.exists() else sim_mod.builtin_scene_path(spec).parent
        scene = sim_mod.load_scene_text(text, base, spec)  # a bad scene is reported here, by file and field
        if sweep_deg is not None or mount_yaw_deg is not None:
            text = yaml.safe_dump(_mount_overrides(yaml.safe_load(text), sweep_deg, mount_yaw_deg), sort_keys=False)
            scene = sim_mod.load_scene_text(text, base, spec)
        name = None
    simulator = sim_mod.Simulator(scene, config=config, seed=seed)
    name = name or getattr(simulator, "scene_name", None) or path.stem
    run_seed = seed if seed is not None else int(getattr(simulator, "seed", 0) or 0)
    return SimInput(simulator=simulator, scene_yaml=text, name=name, seed=run_seed, log_records=log_records)


def _progress(total_s: float | None):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn("simulating"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
        disable=not sys.stderr.isatty(),
    )


def simulate(
    spec: str,
    out: Path,
    *,
    duration_s: float | None = None,
    seed: int | None = None,
    config_path: Path | None = None,
    write_raw: bool = True,
    viewer: Any = None,
    sweep_deg: float | None = None,
    mount_yaw_deg: float | None = None,
) -> str:
    """Runs the simulation into `out`; returns the one-line summary."""
    from radarmap.measurement import LaserScan, Measurement
    from radarmap.recording import McapRecorder, RunInfo
    from radarmap.recording import topics as T

    if duration_s is not None and not duration_s > 0:
        raise InputError(f"--duration: {duration_s} is invalid (expected a positive number of seconds)")
    config = load_sensor_config(config_path) if config_path is not None else None
    # A bad scene fails here, before any file exists.
    inp = open_input(spec, config, seed, sweep_deg=sweep_deg, mount_yaw_deg=mount_yaw_deg)
    sim = inp.simulator
    info = RunInfo(source="simulate", scene_name=inp.name, seed=inp.seed, scene_yaml=inp.scene_yaml, config=sim.config)
    total_s = duration_s if duration_s is not None else getattr(sim, "duration_s", None)
    partial = out.with_name(out.name + ".partial")
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    n_meas = n_scan = 0
    last_t = 0.0
    try:
        with McapRecorder(partial, info, write_raw=write_raw) as rec, _progress(total_s) as bar:
            task = bar.add_task("sim", total=total_s or None)
            for item in inp.records(duration_s):
                rec.write(item)
                if viewer is not None:
                    viewer.write(item)
                if isinstance(item, LaserScan):
                    n_scan += 1
                elif isinstance(item, Measurement):
                    n_meas += 1
                last_t = item.t_s
                bar.update(task, completed=last_t)
        os.replace(partial, out)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    wall_s = time.perf_counter() - t0
    size_mb = out.stat().st_size / 1e6
    raw = "with raw IF" if write_raw and rec.counts.get(T.RAW) else "no raw IF"
    return (
        f"wrote {out}: {inp.name}, {n_meas} measurements ({raw}), {n_scan} laser scans, "
        f"{last_t:.1f} s simulated in {wall_s:.1f} s, {size_mb:.1f} MB"
    )


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def _cmd(
        scene: str = typer.Argument(..., help="Scene file (YAML), built-in scene name (e.g. indoor) or CARMEN log (.log/.log.gz)."),
        output: Path = typer.Option(..., "-o", "--output", help="MCAP log to write."),
        duration: Optional[float] = typer.Option(None, "--duration", help="Seconds to simulate (default: the trajectory)."),
        seed: Optional[int] = typer.Option(None, "--seed", help="Random seed (default: the scene's)."),
        config: Optional[Path] = typer.Option(None, "--config", help="Sensor config YAML overriding the scene's."),
        no_raw: bool = typer.Option(False, "--no-raw", help="Do not log raw IF samples (profiles only)."),
        sweep: Optional[float] = typer.Option(None, "--sweep", help="Sweep the radar ±DEG about its mount yaw (0 = fixed)."),
        mount_yaw: Optional[float] = typer.Option(None, "--mount-yaw", help="Radar mount yaw in degrees (90 = facing left; CARMEN default 90)."),
        rerun: bool = typer.Option(False, "--rerun", help="Also stream to a Rerun viewer (spawned)."),
        rerun_save: Optional[Path] = typer.Option(None, "--rerun-save", help="Also write a Rerun .rrd file."),
        foxglove: bool = typer.Option(False, "--foxglove", help="Also serve a live Foxglove WebSocket (port 8765)."),
    ) -> None:
        """Simulate a scene and record the run as an MCAP log."""
        from radarmap.sinks.viewers import attach_viewers

        with attach_viewers(rerun, rerun_save, foxglove, build_map=True) as viewer:
            line = simulate(scene, output, duration_s=duration, seed=seed, config_path=config, write_raw=not no_raw,
                            viewer=viewer, sweep_deg=sweep, mount_yaw_deg=mount_yaw)
        typer.echo(line)
