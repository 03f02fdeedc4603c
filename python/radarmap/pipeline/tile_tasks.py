"""The two kinds of task of tile-parallel mapping (run by Dask workers; see
docs/scaling.md and radarmap.pipeline.parallel_map).

- `route_part(job, k)`: opens the log itself, reads part k of n of its records
  (`Source.measurements_slice`: for MCAP only those messages are decoded, for
  Oxford only those scans' PNGs are read), computes each measurement's
  conservative footprint (radarmap.mapping.tiling) and writes, block by block,
  one shard file per (part, block): the block's measurements once, and for every
  unit they reach the rows routed there. Returns counts, the shards per unit, the
  first trajectory/beam/laser rows for the overlays and the skip counts of
  measurements that touch nothing — never the measurements.
- `map_unit(job, key, shards)`: reads its unit's rows from its shards in record
  order into a fresh Mapper clipped to the unit's cells and returns those layers,
  their box, the unit's cell updates and the per-measurement counters of the
  measurements whose *home* it is (each measurement has exactly one home unit,
  so these add up to the single-process counters).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.atomic import atomic_path
from radarmap.errors import InputError
from radarmap.mapping import Mapper
from radarmap.mapping import tiling as tl
from radarmap.measurement import BeamRow, LaserScan, Measurement
from radarmap.pipeline.map import MAX_LASER_POINTS, laser_points_xy_m, open_map_source

BLOCK_MEASUREMENTS = 8192  # rows routed at a time: bounds a part task's memory
PART_STRIDE = 1 << 40  # record order key = part · stride + position in the part
FOOTPRINT_PIECES = 4  # radial bands of a beam's footprint (radarmap.mapping.tiling.footprint_boxes)


class _Block:
    """The measurements of one block, as arrays."""

    def __init__(self) -> None:
        self.order: list[int] = []
        self.pose: list[tuple[float, float, float, float]] = []  # t, robot x, y, θ
        self.xyz: list[tuple[float, float, float]] = []
        self.bearing: list[float] = []
        self.width: list[float] = []
        self.range: list[np.ndarray] = []
        self.profile: list[np.ndarray] = []

    def add(self, order: int, m: BeamRow) -> None:
        sx, sy = m.sensor_xy_m
        self.order.append(order)
        self.pose.append((m.t_s, m.robot_x_m, m.robot_y_m, m.robot_theta_rad))
        self.xyz.append((sx, sy, m.mount_z_m))
        self.bearing.append(m.bearing_rad)
        self.width.append(m.beamwidth_rad)
        self.range.append(m.range_m)
        self.profile.append(m.profile)

    def overlay_rows(self, bins: np.ndarray, groups: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
        """run_map's overlay values of every measurement (see _Overlays there): t, x, y, θ,
        sensor x, y, bearing, beamwidth and the range at the profile's maximum (nan: none)."""
        peak = np.full(len(self.order), np.nan)
        for nb, (rows, rng, prof) in groups.items():
            if nb:
                at = np.argmax(prof, axis=1)
                peak[rows] = rng[0, at] if rng.shape[0] == 1 else rng[np.arange(rows.size), at]
        xyz = np.asarray(self.xyz, dtype=np.float64).reshape(-1, 3)
        return np.column_stack([np.asarray(self.pose, dtype=np.float64).reshape(-1, 4), xyz[:, :2],
                                self.bearing, self.width, peak])

    def __len__(self) -> int:
        return len(self.order)


def _range_last(ranges: list[np.ndarray]) -> np.ndarray:
    out = np.full(len(ranges), np.nan)
    for i, r in enumerate(ranges):
        if r.size:
            out[i] = float(r[-1])
    return out


def _step_m(job: dict[str, Any]) -> float:
    step = job["params"].get("interp_step_m")
    return float(step) if step else float(job["resolution_m"])


def _write_shard(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


def _flush(job: dict[str, Any], k: int, j: int, block: _Block, scratch: Mapper, out: dict[str, Any]) -> None:
    """Route one block and write it as one shard (its measurements once, and for every
    unit it reaches the rows routed there); measurements that touch nothing go to `scratch`."""
    res = float(job["resolution_m"])
    unit_cells = tl.TILE_CELLS * int(job["unit_tiles"])
    xyz = np.asarray(block.xyz, dtype=np.float64)
    width = np.asarray(block.width, dtype=np.float64)
    bearing = np.asarray(block.bearing, dtype=np.float64)
    radius = tl.footprint_radius_m(_range_last(block.range), _step_m(job), res, width, line=job["arc"] == "line")
    valid, boxes = tl.footprint_boxes(xyz, bearing, width, radius, res, pieces=FOOTPRINT_PIECES)
    for i in np.flatnonzero(~valid):  # the mapper skips these: count them as it does
        scratch.integrate_arrays(xyz[i], block.bearing[i], width[i], block.range[i], block.profile[i])
    bins = np.array([len(pr) for pr in block.profile], dtype=np.int64)
    groups = {}
    for nb in np.unique(bins).tolist():
        rows = np.flatnonzero(bins == nb)
        rng = np.stack([block.range[i] for i in rows])
        groups[nb] = (rows, rng[:1] if bool(np.all(rng == rng[0])) else rng,
                      np.stack([block.profile[i] for i in rows]))
    out["overlay_meas"].append(block.overlay_rows(bins, groups))
    routes = tl.route(valid, boxes, unit_cells)
    if not routes:
        return
    home = np.floor_divide(boxes[:, 0, :2], unit_cells)  # a corner of the sensor's band: one of its units
    arrays: dict[str, np.ndarray] = {"order": np.asarray(block.order, dtype=np.int64), "xyz": xyz,
                                     "bearing": bearing, "width": width, "bins": bins}
    for nb, (rows, rng, prof) in groups.items():
        arrays[f"rows_{nb}"], arrays[f"range_{nb}"], arrays[f"profile_{nb}"] = rows, rng, prof
    keys = list(routes)
    arrays["unit_keys"] = np.asarray(keys, dtype=np.int64).reshape(-1, 2)
    arrays["unit_ptr"] = np.r_[0, np.cumsum([routes[key].size for key in keys])].astype(np.int64)
    arrays["unit_rows"] = np.concatenate([routes[key] for key in keys]).astype(np.int64)
    arrays["unit_home"] = np.concatenate([np.all(home[routes[key]] == np.asarray(key), axis=1) for key in keys])
    path = Path(job["shard_dir"]) / f"p{k}_b{j}.npz"
    _write_shard(path, arrays)
    for key in keys:
        out["shards"].setdefault(key, []).append(str(path))
        out["unit_rows"][key] = out["unit_rows"].get(key, 0) + int(routes[key].size)
    out["routed_rows"] += int(arrays["unit_rows"].size)


class _PartLaser:
    """The laser points a part contributes to run_map's overlay (see _Overlays there)."""

    def __init__(self) -> None:
        self.laser: list[np.ndarray] = []
        self.n_laser = 0

    def add(self, rec: LaserScan) -> None:
        if self.n_laser < MAX_LASER_POINTS:
            pts = laser_points_xy_m(rec)
            self.laser.append(pts)
            self.n_laser += len(pts)


def _beam_rows(source: Any, k: int, n: int) -> Iterator[Any]:
    """Part k of n of the source's records, every measurement as a BeamRow."""
    if hasattr(source, "beam_rows_slice"):
        yield from source.beam_rows_slice(k, n)
        return
    for rec in source.measurements_slice(k, n):
        yield BeamRow.of(rec) if isinstance(rec, Measurement) else rec


def route_part(job: dict[str, Any], k: int) -> dict[str, Any]:
    """Read part k of job["parts"] of the log and write its routed shards."""
    cpu0 = time.process_time()
    source = open_map_source(Path(job["log"]), job["poses"], job["strict"], job["kind"], part=(k, int(job["parts"])),
                             whole_track=bool(job.get("whole_track")))
    scratch = Mapper(resolution_m=job["resolution_m"], algorithm=job["algorithm"], **job["params"])
    # overlay_meas: every measurement's overlay row (72 bytes each: trajectory.csv keeps every pose).
    out: dict[str, Any] = {"part": k, "records": 0, "measurements": 0, "not_radar": 0, "shards": {},
                           "routed_rows": 0, "unit_rows": {}, "t_first": None, "t_last": None, "overlay_meas": []}
    ov = _PartLaser()
    block, j, last_t = _Block(), 0, -math.inf
    for pos, rec in enumerate(_beam_rows(source, k, int(job["parts"]))):
        out["records"] += 1
        if not isinstance(rec, BeamRow):
            out["not_radar"] += not isinstance(rec, LaserScan)
            if isinstance(rec, LaserScan):
                ov.add(rec)
            continue
        if rec.t_s < last_t:
            raise InputError(f"{job['log']}: record {pos + 1} of part {k}: t_s {rec.t_s} is invalid for tile-parallel "
                             f"mapping (expected >= {last_t}, time order; map without --workers to skip it)")
        last_t = rec.t_s
        if out["t_first"] is None:
            out["t_first"] = rec.t_s
        out["measurements"] += 1
        block.add(k * PART_STRIDE + pos, rec)
        if len(block) >= BLOCK_MEASUREMENTS:
            _flush(job, k, j, block, scratch, out)
            block, j = _Block(), j + 1
    if len(block):
        _flush(job, k, j, block, scratch, out)
    out["t_last"] = None if out["t_first"] is None else last_t
    st = scratch.stats
    if st["cells_updated"]:
        raise RuntimeError(f"part {k}: a measurement judged to touch nothing updated {st['cells_updated']} cells "
                           "(the footprint is not conservative)")
    out["scratch"] = {"integrated": st["integrated"], "no_information": st.get("no_information", 0),
                      "skipped": dict(st["skipped"])}
    out["overlay_meas"] = np.concatenate([np.empty((0, 9)), *out["overlay_meas"]])
    out["overlay_laser"] = ov.laser
    out["pose_stamps_off"] = int(source.metadata.get("pose_stamps_off", 0))
    out["pid"] = os.getpid()
    out["cpu_s"] = time.process_time() - cpu0
    return out


def _runs(a: np.ndarray, b: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of the runs of equal (a, b)."""
    change = np.flatnonzero((np.diff(a) != 0) | (np.diff(b.astype(np.int64)) != 0)) + 1
    edges = np.r_[0, change, a.size]
    return [(int(x), int(y)) for x, y in zip(edges[:-1], edges[1:])]


def _stats_delta(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    return {"integrated": after["integrated"] - before["integrated"],
            "no_information": after.get("no_information", 0) - before.get("no_information", 0),
            "cells_updated": after["cells_updated"] - before["cells_updated"],
            "skipped": {r: after["skipped"][r] - before["skipped"].get(r, 0) for r in after["skipped"]}}


def add_stats(total: dict[str, Any], d: dict[str, Any]) -> None:
    for name in ("integrated", "no_information", "cells_updated"):
        total[name] = total.get(name, 0) + int(d.get(name, 0))
    sk = total.setdefault("skipped", {})
    for r, v in d.get("skipped", {}).items():
        sk[r] = sk.get(r, 0) + int(v)


def _replay_shard(mapper: Mapper, path: str, key: tuple[int, int], total: dict[str, Any]) -> int:
    """The rows of one shard routed to `key`, in record order, into `mapper`; the
    home rows' counters are added to `total`. Returns the rows."""
    with np.load(path) as z:
        keys = z["unit_keys"]
        i = int(np.flatnonzero((keys[:, 0] == key[0]) & (keys[:, 1] == key[1]))[0])
        ptr = z["unit_ptr"]
        rows = z["unit_rows"][ptr[i]:ptr[i + 1]]
        home = z["unit_home"][ptr[i]:ptr[i + 1]]
        bins = z["bins"][rows]
        xyz, bearing, width = z["xyz"], z["bearing"], z["width"]
        groups = {int(nb): (z[f"rows_{nb}"], z[f"range_{nb}"], z[f"profile_{nb}"]) for nb in np.unique(bins)}
        order = z["order"]
    for a, b in _runs(bins, home):
        sel = rows[a:b]
        g_rows, g_range, g_prof = groups[int(bins[a])]
        at = np.searchsorted(g_rows, sel)
        rng = g_range[0] if g_range.shape[0] == 1 else g_range[at]
        before = mapper.stats
        try:
            mapper.integrate_batch(xyz[sel], bearing[sel], width[sel], rng, g_prof[at])
        except InputError as exc:
            o = int(order[sel[0]])
            raise InputError(f"records from part {o // PART_STRIDE}, record {o % PART_STRIDE + 1}: {exc}") from None
        d = _stats_delta(before, mapper.stats)
        # Every unit updates only its own cells: cell updates add up over all rows; the
        # per-measurement counters over each measurement's home unit only.
        add_stats(total, d if home[a] else {"cells_updated": d["cells_updated"]})
    return int(rows.size)


def map_unit(job: dict[str, Any], key: tuple[int, int], shards: list[str]) -> dict[str, Any]:
    """Map one unit from its shards (in record order), clipped to the unit's cells;
    returns its layers and box, and the counters of the measurements whose home it is."""
    cpu0 = time.process_time()
    key = (int(key[0]), int(key[1]))
    unit_cells = tl.TILE_CELLS * int(job["unit_tiles"])
    mapper = Mapper(resolution_m=job["resolution_m"], algorithm=job["algorithm"], **job["params"])
    mapper.clip_to_cells(*tl.unit_bounds(key, unit_cells))
    home: dict[str, Any] = {}
    n_rows = 0
    for path in shards:
        try:
            n_rows += _replay_shard(mapper, path, key, home)
        except InputError as exc:
            raise InputError(f"unit {key} (cells col {key[0] * unit_cells}…, row {key[1] * unit_cells}…), "
                             f"shard {Path(path).name}: {exc}") from None
    export = {**mapper.layers(), "origin_xy_m": mapper.origin_xy_m}
    st = mapper.stats
    return {"key": key, "result": tl.unit_result(export, key, unit_cells, float(job["resolution_m"])),
            "home": home, "rows": n_rows, "tiles": int(st.get("tiles", 0)),
            "bytes_allocated": int(st.get("bytes_allocated", 0)), "pid": os.getpid(),
            "cpu_s": time.process_time() - cpu0}
