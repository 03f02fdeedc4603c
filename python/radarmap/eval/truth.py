"""Ground truth from lidar logs: an occupancy grid and a radar scene.

`lidar_truth_map` ray-casts every scan of a CARMEN log (or any LaserScan
iterable): cells along a beam are passed (free), the cell of the return is
hit (occupied); readings at the scanner's maximum are no hit and clear only
the first `no_return_free_m` metres. Evidence is added in log-odds
(hit +`l_hit`, pass `l_pass`, clamped), so a wall that is hit often stays
occupied although grazing beams cross it.

`truth_scene` vectorises the occupied cells into wall segments (connected
components, then recursive principal-axis splitting until every cell lies
within `fit_tol_m` of its segment) and returns a SPEC §4 scene dict.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from radarmap.errors import InputError
from radarmap.eval.grid import Grid
from radarmap.measurement import LaserScan
from radarmap.sources.base import Trajectory

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196


def _beams_world(scans: list[LaserScan], max_use_m: float, no_return_free_m: float):
    """Per beam: start xy, direction, free length, and whether it ends in a hit."""
    sx, sy, ang, rng, hit = [], [], [], [], []
    for s in scans:
        r = np.asarray(s.ranges_m, dtype=np.float64)
        a = s.robot.theta_rad + s.mount_yaw_rad + s.angle_min_rad + np.arange(r.size) * s.angle_increment_rad
        is_hit = np.isfinite(r) & (r < s.max_range_m * (1 - 1e-6)) & (r <= max_use_m) & (r > 0)
        free = np.where(is_hit, r, np.minimum(np.nan_to_num(r, nan=0.0, posinf=s.max_range_m),
                                              no_return_free_m))
        sx.append(np.full(r.size, s.robot.x_m))
        sy.append(np.full(r.size, s.robot.y_m))
        ang.append(a)
        rng.append(free)
        hit.append(is_hit)
    return (np.concatenate(sx), np.concatenate(sy), np.concatenate(ang),
            np.concatenate(rng), np.concatenate(hit))


def lidar_truth_map(scans: Iterable[LaserScan] | str | Path, *, resolution_m: float = 0.1,
                    margin_m: float = 1.0, max_use_m: float = 40.0, no_return_free_m: float = 10.0,
                    l_hit: float = 2.0, l_pass: float = -0.4, l_clamp: float = 8.0,
                    chunk_beams: int = 4096) -> Grid:
    """Occupancy grid from laser scans (a CARMEN log path or LaserScan records).

    Returns a `Grid` (p in [0,1], known mask, origin_xy_m, resolution_m) covering
    every hit and every pose plus `margin_m`.
    """
    if isinstance(scans, (str, Path)):
        from radarmap.sources import open_source

        scans = [m for m in open_source(scans).measurements() if isinstance(m, LaserScan)]
    scans = list(scans)
    if not scans:
        raise InputError("lidar_truth_map: no LaserScan records, expected at least one")
    sx, sy, ang, rng, hit = _beams_world(scans, max_use_m, no_return_free_m)
    ex, ey = sx + rng * np.cos(ang), sy + rng * np.sin(ang)
    lo = np.floor(np.array([min(ex.min(), sx.min()), min(ey.min(), sy.min())]) - margin_m)
    hi = np.array([max(ex.max(), sx.max()), max(ey.max(), sy.max())]) + margin_m
    cols, rows = (np.ceil((hi - lo) / resolution_m)).astype(int)
    n_cells = rows * cols
    passes = np.zeros(n_cells, dtype=np.int64)
    hits = np.zeros(n_cells, dtype=np.int64)

    def flat(x, y):
        c = np.floor((x - lo[0]) / resolution_m).astype(np.int64)
        r = np.floor((y - lo[1]) / resolution_m).astype(np.int64)
        return r * cols + c

    hits += np.bincount(flat(ex[hit], ey[hit]), minlength=n_cells)
    step = resolution_m / 2  # half a cell: no cell on a beam is skipped
    for k in range(0, len(sx), chunk_beams):
        sl = slice(k, k + chunk_beams)
        n_steps = int(np.ceil(rng[sl].max() / step)) if rng[sl].size else 0
        if n_steps == 0:
            continue
        d = np.arange(n_steps) * step
        # stop half a cell short of the return so the hit cell is not also passed
        valid = d[None, :] < (rng[sl] - np.where(hit[sl], step, 0.0))[:, None]
        px = sx[sl, None] + d[None, :] * np.cos(ang[sl])[:, None]
        py = sy[sl, None] + d[None, :] * np.sin(ang[sl])[:, None]
        cells = flat(px[valid], py[valid])
        # one pass per beam and cell, however many samples fall in it
        beam = np.broadcast_to(np.arange(px.shape[0])[:, None], px.shape)[valid]
        key = np.unique(beam.astype(np.int64) * n_cells + cells)
        passes += np.bincount(key % n_cells, minlength=n_cells)
    logodds = np.clip(hits * l_hit + passes * l_pass, -l_clamp, l_clamp)
    p = 1.0 / (1.0 + np.exp(-logodds))
    known = (hits + passes) > 0
    return Grid(p.reshape(rows, cols), known.reshape(rows, cols), (float(lo[0]), float(lo[1])),
                resolution_m)


def _split_fit(pts: np.ndarray, tol_m: float, min_len_m: float, gap_m: float, out: list) -> None:
    """Fit segments to a point set: principal axis, split at the worst point."""
    centre = pts.mean(axis=0)
    if len(pts) < 2:
        return
    u, s, vt = np.linalg.svd(pts - centre, full_matrices=False)
    axis = vt[0]
    t = (pts - centre) @ axis
    dev = np.abs((pts - centre) @ np.array([-axis[1], axis[0]]))
    ts = np.sort(t)
    gaps = np.diff(ts)
    if gaps.size and gaps.max() > gap_m:  # collinear pieces with a gap are separate walls
        cut = ts[np.argmax(gaps)]
        _split_fit(pts[t <= cut], tol_m, min_len_m, gap_m, out)
        _split_fit(pts[t > cut], tol_m, min_len_m, gap_m, out)
        return
    if dev.max() <= tol_m or len(pts) < 4:
        a, b = centre + t.min() * axis, centre + t.max() * axis
        if np.hypot(*(b - a)) >= min_len_m:
            out.append((a, b))
        return
    worst = t[np.argmax(dev)]
    cut = worst if (t.min() < worst < t.max()) else np.median(t)
    left, right = pts[t <= cut], pts[t > cut]
    if len(left) == 0 or len(right) == 0:
        left, right = pts[t <= np.median(t)], pts[t > np.median(t)]
    if len(left) == 0 or len(right) == 0:
        return
    _split_fit(left, tol_m, min_len_m, gap_m, out)
    _split_fit(right, tol_m, min_len_m, gap_m, out)


def wall_segments(grid: Grid, *, occupied_thresh: float = OCCUPIED_THRESH, fit_tol_m: float | None = None,
                  min_cells: int = 3, min_len_m: float | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Occupied cells → list of (start_xy, end_xy) segments in metres."""
    from scipy import ndimage

    res = grid.resolution_m
    fit_tol_m = 1.0 * res if fit_tol_m is None else fit_tol_m
    min_len_m = res if min_len_m is None else min_len_m
    occ = grid.known & (grid.p >= occupied_thresh)
    labels, n = ndimage.label(occ, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return []
    rows, cols = np.nonzero(labels)
    lab = labels[rows, cols]
    order = np.argsort(lab, kind="stable")
    rows, cols, lab = rows[order], cols[order], lab[order]
    starts = np.searchsorted(lab, np.arange(1, n + 1))
    ends = np.append(starts[1:], len(lab))
    xy = np.column_stack([grid.origin_xy_m[0] + (cols + 0.5) * res,
                          grid.origin_xy_m[1] + (rows + 0.5) * res])
    segs: list = []
    for a, b in zip(starts, ends):
        if b - a >= min_cells:
            _split_fit(xy[a:b], fit_tol_m, min_len_m, 2.5 * res, segs)
    return segs


def rasterize_segments(segments, like: Grid) -> np.ndarray:
    """Bool mask of `like`'s cells touched by the segments (for checking the fit)."""
    mask = np.zeros(like.shape, dtype=bool)
    for a, b in segments:
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / (like.resolution_m / 2))) + 1)
        s = np.linspace(0, 1, n)
        r, c, inside = like.cell_of(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]))
        mask[r[inside], c[inside]] = True
    return mask


def truth_scene(log: str | Path, *, name: str | None = None, material: str = "brick",
                resolution_m: float = 0.1, raster: bool = False, out_dir: str | Path | None = None,
                grid: Grid | None = None, **map_options: Any) -> dict:
    """A SPEC §4 scene derived from a CARMEN log's lidar map.

    Walls: one two-point polyline per fitted segment, `material`, thickness one
    cell. Robot: the log's (corrected) trajectory; with `out_dir` it is written
    to `out_dir/trajectory.csv` (columns t,x,y,theta) and referenced by file,
    otherwise `robot.trajectory.rows` holds the same rows. Sensor mount
    side-facing (yaw 90°). `raster=True` adds `raster` with the truth grid
    arrays (p, known, origin_xy_m, resolution_m).
    """
    from radarmap.sources import open_source
    from radarmap.sources.timebase import recovered_timebase

    src = open_source(log)
    scans = [m for m in src.measurements() if isinstance(m, LaserScan)]
    grid = grid or lidar_truth_map(scans, resolution_m=resolution_m, **map_options)
    traj: Trajectory = src.ground_truth_poses() or src.trajectory()
    segs = wall_segments(grid)
    walls = [{"material": material, "thickness": grid.resolution_m,
              "points": [[round(float(a[0]), 3), round(float(a[1]), 3)],
                         [round(float(b[0]), 3), round(float(b[1]), 3)]]} for a, b in segs]
    rows = np.round(traj.as_array(), 6).tolist()
    trajectory: dict[str, Any] = {"file": "trajectory.csv"}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "trajectory.csv", "w") as f:
            f.write("t,x,y,theta\n")
            f.writelines(f"{t:.6f},{x:.6f},{y:.6f},{th:.6f}\n" for t, x, y, th in rows)
    else:
        trajectory["rows"] = rows
    max_range = max(s.max_range_m for s in scans)
    scene: dict[str, Any] = {
        "name": name or Path(log).name.split(".")[0],
        "walls": walls,
        "targets": [],
        "robot": {"trajectory": trajectory},
        "sensor": {"mount": {"x": 0.0, "y": 0.0, "z": 0.5, "yaw_deg": 90}},
        "laser": {"beams": len(scans[0].ranges_m),
                  "fov_deg": round(math.degrees(scans[0].angle_increment_rad * (len(scans[0].ranges_m) - 1)), 3),
                  "max_range_m": float(max_range)},
        "source": {"log": str(log), "kind": src.kind, "n_scans": len(scans),
                   "timebase": recovered_timebase(src.metadata)},
    }
    if raster:
        scene["raster"] = {"p": grid.p, "known": grid.known, "origin_xy_m": list(grid.origin_xy_m),
                           "resolution_m": grid.resolution_m}
    if out_dir is not None:
        import yaml

        plain = {k: v for k, v in scene.items() if k != "raster"}
        with open(Path(out_dir) / "scene.yaml", "w") as f:
            yaml.safe_dump(plain, f, sort_keys=False)
    return scene
