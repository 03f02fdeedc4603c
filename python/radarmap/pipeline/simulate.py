"""Simulating into a log: the pipeline behind `radarmap simulate` (and the demo).

SCENE is a scene file (SPEC §4), a built-in name (e.g. `indoor`) or a CARMEN
log (radarmap.pipeline.inputs). The log is written to `OUT.partial` and renamed
to OUT when complete (radarmap.atomic.partial_log), so OUT is either a whole log
or absent.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from radarmap.errors import InputError
from radarmap.pipeline.inputs import load_sensor_config, open_input


def _progress():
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
    from radarmap.atomic import partial_log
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
    t0 = time.perf_counter()
    n_meas = n_scan = 0
    last_t = 0.0
    with partial_log(out) as partial, McapRecorder(partial, info, write_raw=write_raw) as rec, _progress() as bar:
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
    wall_s = time.perf_counter() - t0
    size_mb = out.stat().st_size / 1e6
    raw = "with raw IF" if write_raw and rec.counts.get(T.RAW) else "no raw IF"
    return (
        f"wrote {out}: {inp.name}, {n_meas} measurements ({raw}), {n_scan} laser scans, "
        f"{last_t:.1f} s simulated in {wall_s:.1f} s, {size_mb:.1f} MB"
    )
