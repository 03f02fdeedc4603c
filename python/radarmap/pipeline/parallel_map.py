"""Tile-parallel mapping on Dask (`radarmap map LOG -o DIR --workers N` or
`--scheduler tcp://HOST:8786`): the same map files as `run_map`, identical bit
for bit for the tile-exact algorithms (thesis, bayes). See docs/scaling.md.

Two rounds of tasks: `parts` tasks each read their own part of the log and write
routed shards (radarmap.pipeline.tile_tasks.route_part); then one task per work
unit replays its shards (map_unit). The driver only sees counts, overlay rows
and per-unit layers, merges them (radarmap.mapping.tiling.merge_units) and
writes the outputs; the shards live in a scratch folder beside the outputs
(every worker must see it and the log at the same paths) and are removed after.
"""

from __future__ import annotations

import math
import shutil
import time
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import InputError
from radarmap.mapping import Mapper
from radarmap.mapping import tiling as tl
from radarmap.mapping.mapdata import MapData
from radarmap.pipeline.map import _Overlays, write_map_outputs
from radarmap.pipeline.tile_tasks import add_stats, map_unit, route_part
from radarmap.sinks.mapfiles import write_map_png


def check_workers(workers: int | None, scheduler: str | None) -> None:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 512):
        raise InputError(f"--workers: {workers!r} is invalid (expected an integer 1 … 512)")
    if workers is not None and scheduler is not None:
        raise InputError("--scheduler: is invalid with --workers (expected one: a LocalCluster of N workers, "
                         "or an existing cluster)")
    if scheduler is not None and not (isinstance(scheduler, str) and "://" in scheduler):
        raise InputError(f"--scheduler: {scheduler!r} is invalid (expected an address like tcp://HOST:8786)")


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None, processes: bool = True) -> Iterator[Any]:
    """A Client of a fresh LocalCluster (N single-threaded worker processes; threads
    of this process with `processes=False`) or of the scheduler at `scheduler`."""
    from dask.distributed import Client, LocalCluster

    check_workers(workers, scheduler)
    if scheduler is not None:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=processes, dashboard_address=":0",
                      memory_limit=0) as cluster, Client(cluster) as client:
        yield client


def _progress(console: Any, enabled: bool):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("[bold]{task.description}[/]"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), console=console, disable=not enabled, transient=True)


def _gather(client: Any, futures: list[Any], bar: Any, what: str) -> list[Any]:
    """Results in submission order, a bar over them; the first failure cancels the rest."""
    from dask.distributed import as_completed

    task = bar.add_task(what, total=len(futures))
    try:
        for fut in as_completed(futures):
            fut.result()  # re-raises the task's error here
            bar.advance(task)
    except BaseException:
        client.cancel(futures)
        raise
    return [f.result() for f in futures]


def _route(client: Any, job: dict[str, Any], bar: Any) -> list[dict[str, Any]]:
    """The part round. Where a part found poses stamped other than their log time, the
    chunk index cannot bound what the others' records need: again, every part reading
    the whole pose track (its shards are rewritten whole)."""
    parts = range(int(job["parts"]))
    res = _gather(client, [client.submit(route_part, job, k, pure=False) for k in parts], bar, "reading and routing")
    if any(p["pose_stamps_off"] for p in res):
        job["whole_track"] = True
        res = _gather(client, [client.submit(route_part, job, k, pure=False) for k in parts], bar,
                      "reading and routing (whole pose track)")
    return res


def _check_time_order(parts: list[dict[str, Any]], log: str) -> None:
    last = -math.inf
    for p in parts:
        if p["t_first"] is None:
            continue
        if p["t_first"] < last:
            raise InputError(f"{log}: part {p['part']}: first t_s {p['t_first']} is invalid for tile-parallel mapping "
                             f"(expected >= {last}, the last of the part before; map without --workers)")
        last = p["t_last"]


def _overlays(parts: list[dict[str, Any]]) -> _Overlays:
    """run_map's overlays, replayed from the parts' first rows in record order."""
    ov = _Overlays()
    for p in parts:
        ov.add_measurement_rows(p["overlay_meas"])
        ov.n_meas += p["measurements"] - len(p["overlay_meas"])
        for pts in p["overlay_laser"]:
            ov.add_laser_points(pts)
    return ov


def _layer_dtypes(results: list[dict[str, Any]], algorithm: str, resolution_m: float,
                  params: dict[str, Any]) -> dict[str, Any]:
    """The export's layer names and types (from a unit, else from an empty mapper)."""
    layers = results[0]["layers"] if results else Mapper(resolution_m, algorithm, **params).layers()
    return {k: v.dtype for k, v in layers.items()}


def _summary(parts: list[dict[str, Any]], units: list[dict[str, Any]]) -> dict[str, Any]:
    total: dict[str, Any] = {}
    for p in parts:
        add_stats(total, p["scratch"])
    for u in units:
        add_stats(total, u["home"])
    return total


def _write_outputs(client: Any, outdir: Path, m: MapData, overlays: _Overlays, input_name: str,
                   poses: str) -> dict[str, Path]:
    """run_map's files. The picture is drawn on a worker while this process writes the
    others; the map goes to that worker directly (not through the scheduler), the path
    resolved for it (a worker may run in another directory)."""
    [m_on_worker] = client.scatter([m], direct=True)
    png = client.submit(write_map_png, outdir.resolve(), m_on_worker, pure=False)
    try:
        paths = write_map_outputs(outdir, m, overlays, input_name=input_name, poses=poses, png=False)
        try:
            paths["png"] = outdir / Path(png.result()).name
        except Exception:  # e.g. that worker died, and the map with it: draw it here (a real error recurs here)
            paths["png"] = write_map_png(outdir, m)
    finally:
        client.cancel([png, m_on_worker])
    return paths


def run_map_parallel(log: Path, outdir: Path, client: Any, algorithm: str = "thesis", resolution_m: float = 0.05,
                     params: dict[str, Any] | None = None, input_name: str = "", poses: str = "truth",
                     strict: bool = False, kind: str | None = None, unit_tiles: int = tl.DEFAULT_UNIT_TILES,
                     parts: int | None = None, progress: bool = True, console: Any = None) -> dict[str, Any]:
    """Map the log at `log` on the Dask cluster of `client` and write the map files
    into `outdir` (as run_map). `parts`: tasks reading the log (default: one per
    worker); `unit_tiles`: a work unit's side in 64-cell tiles."""
    from rich.console import Console

    tl.check_tile_exact(algorithm)
    tl.check_unit_tiles(unit_tiles)
    if poses == "slam":
        # The pose graph is one global step over the whole drive; the parts would each solve their own.
        raise InputError("--workers: tile-parallel mapping is invalid with --poses slam (the SLAM estimates the "
                         "whole trajectory at once; expected --poses truth or odometry, or map without --workers)")
    params = dict(params or {})
    Mapper(resolution_m=resolution_m, algorithm=algorithm, **params)  # bad parameters fail here, before any task
    console = console or Console(stderr=True)
    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    n_parts = parts or n_workers
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    shard_dir = outdir / f".radarmap-shards-{uuid.uuid4().hex[:12]}"
    shard_dir.mkdir()
    job = {"log": str(Path(log).resolve()), "poses": poses, "strict": strict, "kind": kind,
           "algorithm": algorithm, "resolution_m": float(resolution_m), "params": params,
           "unit_tiles": int(unit_tiles), "parts": n_parts, "shard_dir": str(shard_dir.resolve()),
           "arc": str(Mapper(resolution_m, algorithm, **params).params.get("arc", "exact"))}
    t0, cpu0 = time.perf_counter(), time.process_time()
    try:
        with _progress(console, progress) as bar:
            part_res = _route(client, job, bar)
            _check_time_order(part_res, str(log))
            t_route = time.perf_counter() - t0
            shards: dict[tuple[int, int], list[str]] = {}
            unit_rows: dict[tuple[int, int], int] = {}
            for p in part_res:
                for key, paths in p["shards"].items():
                    shards.setdefault(key, []).extend(paths)
                    unit_rows[key] = unit_rows.get(key, 0) + p["unit_rows"][key]
            # Most rows (a unit's cost) first: the last task to start is then a small one.
            keys = sorted(shards, key=lambda k: (-unit_rows[k], k))
            unit_res = _gather(client, [client.submit(map_unit, job, key, shards[key], pure=False) for key in keys],
                               bar, "mapping units")
    finally:
        shutil.rmtree(shard_dir, ignore_errors=True)
    t_map = time.perf_counter() - t0 - t_route
    n_meas = sum(p["measurements"] for p in part_res)
    n_records = sum(p["records"] for p in part_res)
    if n_meas == 0:
        raise InputError(f"{input_name or 'input'}: no radar measurements in {n_records} records (expected range "
                         "profiles; a lidar-only log such as CARMEN needs `radarmap simulate LOG` first)")
    results = [u["result"] for u in unit_res if u["result"] is not None]
    dtypes = _layer_dtypes(results, algorithm, resolution_m, params)
    layers, origin = tl.merge_units(results, float(resolution_m), dtypes)
    overlays = _overlays(part_res)
    m = MapData(resolution_m=float(resolution_m), origin_xy_m=origin, layers=layers, algorithm=algorithm,
                params=Mapper(resolution_m=resolution_m, algorithm=algorithm, **params).params,
                overlays=overlays.as_dict())
    paths = _write_outputs(client, outdir, m, overlays, input_name, poses)
    st = _summary(part_res, unit_res)
    h, w = m.shape
    rows = sum(u["rows"] for u in unit_res)
    return {
        "records": n_records, "measurements": n_meas, "integrated": st["integrated"],
        "skipped": {k: v for k, v in st["skipped"].items() if v}, "cells_updated": st["cells_updated"],
        "shape": (h, w), "origin_xy_m": m.origin_xy_m, "known_cells": int(np.count_nonzero(m.known)),
        "seconds": time.perf_counter() - t0, "paths": paths,
        "parallel": {"workers": n_workers, "parts": n_parts, "units": len(keys), "unit_tiles": int(unit_tiles),
                     "routed_rows": rows, "replication": rows / max(1, n_meas - sum(
                         sum(p["scratch"]["skipped"].values()) for p in part_res)),
                     "route_s": t_route, "map_s": t_map,
                     "route_cpu_s": sum(p["cpu_s"] for p in part_res), "units_cpu_s": sum(u["cpu_s"] for u in unit_res),
                     "driver_cpu_s": time.process_time() - cpu0,
                     "max_unit_bytes": max((u["bytes_allocated"] for u in unit_res), default=0)},
    }
