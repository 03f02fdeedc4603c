"""Tile-parallel mapping, the geometry: which work unit of tiles a measurement can
touch, and how per-unit maps merge into the one map a single process makes.

A *work unit* is a square block of `unit_tiles` × `unit_tiles` grid tiles (64 × 64
cells each), world-anchored like the cells: unit (ucol, urow) holds cells
col ∈ [ucol·U, (ucol+1)·U), row ∈ [urow·U, (urow+1)·U) with U = 64·unit_tiles.

A measurement's *footprint* covers its beam wedge (sensor position, bearing ±
beamwidth/2) out to a conservative outer radius (`footprint_radius_m`) with the
bounding boxes of a few radial bands of the wedge, padded by `PAD_CELLS` cells;
it is routed to every unit one of those boxes meets. Every cell the Rust mapper visits for the measurement lies in
that box, so a unit that replays, in time order, exactly the measurements routed
to it computes its own cells as one process does — for algorithms whose update of
a cell depends only on that cell and the measurement (`TILE_EXACT`).

Each unit's mapper is clipped to the unit's cells (`Mapper.clip_to_cells`), so the
cell work is split, not repeated; only a measurement's interpretation is done
again in every unit it reaches. The merge (`merge_units`) rebuilds the
single-process export: its bounding box is the union of the units' boxes, each
cell comes from its unit, and cells no unit visited hold the grid's initial
values (`FILL`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from radarmap.errors import InputError

TILE_CELLS = 64
DEFAULT_UNIT_TILES = 16
PAD_CELLS = 2
# |x|, |y| beyond this cannot be a pose (radarmap-grid MAX_ABS_POSITION_M): skipped, touches nothing.
MAX_ABS_POSITION_M = 1.0e6

TILE_EXACT: dict[str, bool] = {"thesis": True, "bayes": True, "arc-carving": False, "octomap": False}
"""Whether an algorithm's map is identical when computed per work unit."""

NOT_EXACT_WHY: dict[str, str] = {
    "arc-carving": ("its second pass shares each echo along its whole arc, normalised over cells of several units, "
                    "which the Dask path does not yet sum across units (docs/scaling.md)"),
    "octomap": "it is a Python baseline on one octree, not a tiled grid",
}

# Initial layer values of a cell no measurement visited (radarmap-grid TileGrid::export;
# bayes keeps log-odds 0, exported as p = 0.5 as well).
FILL: dict[str, float] = {"occupancy": 0.5, "normal_x": 0.0, "normal_y": 0.0, "a_max": 0.0, "direction_mask": 0,
                          "p_min": 0.5, "known": 0}


def check_tile_exact(algorithm: str) -> None:
    """InputError unless `algorithm` maps identically per work unit."""
    if not TILE_EXACT.get(algorithm, False):
        why = NOT_EXACT_WHY.get(algorithm, "it does not declare itself tile-exact")
        raise InputError(f"--workers: --algorithm {algorithm} is invalid for tile-parallel mapping ({why}; "
                         "expected --algorithm thesis or bayes, or map without --workers in one process)")


def check_unit_tiles(unit_tiles: Any) -> int:
    if isinstance(unit_tiles, bool) or not isinstance(unit_tiles, int) or not 1 <= unit_tiles <= 1024:
        raise InputError(f"unit_tiles: {unit_tiles!r} is invalid (expected an integer 1 … 1024 tiles of 64 cells)")
    return unit_tiles


def footprint_radius_m(range_last_m: np.ndarray, step_m: float, resolution_m: float,
                       beamwidth_rad: np.ndarray, line: bool = False) -> np.ndarray:
    """Outer radius that no visited cell centre exceeds: the interpolated bins end at
    most half a step past the last range bin (one more step and one more cell of
    margin); line arcs (`line`) reach up to 1/cos(h) further at the wedge's edges."""
    r = np.asarray(range_last_m, dtype=np.float64) + step_m + resolution_m
    if not line:
        return r
    h = 0.5 * np.asarray(beamwidth_rad, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return r / np.cos(h)


def _within(angle: np.ndarray, lo: np.ndarray, width: np.ndarray) -> np.ndarray:
    """angle ∈ [lo, lo + width] on the circle."""
    return np.mod(angle - lo, 2 * math.pi) <= width


def _annulus_boxes(x, y, lo, w, r_in, r_out):
    """Bounding boxes (x_min, y_min, x_max, y_max) of the wedge [lo, lo + w] between radii r_in and r_out."""
    ends = [(r, a) for r in (r_in, r_out) for a in (lo, lo + w)]
    xs = [x + r * np.cos(a) for r, a in ends]
    ys = [y + r * np.sin(a) for r, a in ends]
    x_min, x_max = np.minimum.reduce(xs), np.maximum.reduce(xs)
    y_min, y_max = np.minimum.reduce(ys), np.maximum.reduce(ys)
    # The outer arc's extreme points where the wedge contains their direction.
    x_max = np.where(_within(np.zeros_like(lo), lo, w), x + r_out, x_max)
    y_max = np.where(_within(np.full_like(lo, 0.5 * math.pi), lo, w), y + r_out, y_max)
    x_min = np.where(_within(np.full_like(lo, math.pi), lo, w), x - r_out, x_min)
    y_min = np.where(_within(np.full_like(lo, 1.5 * math.pi), lo, w), y - r_out, y_min)
    return x_min, y_min, x_max, y_max


def footprint_boxes(sensor_xyz_m: np.ndarray, bearing_rad: np.ndarray, beamwidth_rad: np.ndarray,
                    radius_m: np.ndarray, resolution_m: float, pieces: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(valid (n,), boxes (n, pieces, 4) inclusive cell bounds col0, row0, col1, row1):
    the wedge out to `radius_m` cut into `pieces` radial bands, each band's bounding
    box padded by PAD_CELLS (more bands: a tighter cover of a long thin beam; band 0
    holds the sensor). A measurement the mapper would skip (non-finite or
    out-of-range pose, bad beamwidth, no finite radius) is not valid: it touches no cell."""
    xyz = np.asarray(sensor_xyz_m, dtype=np.float64)
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    b = np.asarray(bearing_rad, dtype=np.float64)
    w = np.asarray(beamwidth_rad, dtype=np.float64)
    r = np.asarray(radius_m, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        valid = (np.isfinite(x) & np.isfinite(y) & np.isfinite(z) & np.isfinite(b) & (np.abs(x) <= MAX_ABS_POSITION_M)
                 & (np.abs(y) <= MAX_ABS_POSITION_M) & (w > 0) & (w < math.pi) & np.isfinite(r) & (r > 0))
    x, y, b, w, r = (np.where(valid, v, 0.0) for v in (x, y, b, w, r))
    lo = b - 0.5 * w
    out = np.empty((x.size, pieces, 4), dtype=np.int64)
    for i in range(pieces):
        x_min, y_min, x_max, y_max = _annulus_boxes(x, y, lo, w, r * (i / pieces), r * ((i + 1) / pieces))
        out[:, i, 0] = np.floor(x_min / resolution_m) - PAD_CELLS
        out[:, i, 1] = np.floor(y_min / resolution_m) - PAD_CELLS
        out[:, i, 2] = np.floor(x_max / resolution_m) + PAD_CELLS
        out[:, i, 3] = np.floor(y_max / resolution_m) + PAD_CELLS
    return valid, out


def route(valid: np.ndarray, boxes: np.ndarray, unit_cells: int) -> dict[tuple[int, int], np.ndarray]:
    """Measurement indices (ascending, once each) per unit (ucol, urow) whose cells
    one of the measurement's boxes (n, pieces, 4) meets."""
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return {}
    pieces = boxes.shape[1]
    u = np.floor_divide(boxes[idx].reshape(-1, 4), unit_cells)
    meas = np.repeat(idx, pieces)
    spans = (u[:, 2] - u[:, 0] + 1) * (u[:, 3] - u[:, 1] + 1)
    rows = np.repeat(meas, spans)
    start = np.repeat(np.cumsum(spans) - spans, spans)
    k = np.arange(rows.size) - start
    ncols = np.repeat(u[:, 2] - u[:, 0] + 1, spans)
    ucol = np.repeat(u[:, 0], spans) + k % ncols
    urow = np.repeat(u[:, 1], spans) + k // ncols
    # One int64 key per (unit, measurement), unit-major: a 1-D sort instead of a row-wise unique.
    c0, r0 = int(ucol.min()), int(urow.min())
    n_rows_u, n_meas = int(urow.max()) - r0 + 1, int(valid.size)
    if (int(ucol.max()) - c0 + 1) * n_rows_u * n_meas >= 1 << 62:  # the key would not fit: rows as they are
        triples = np.unique(np.stack([ucol, urow, rows], axis=1), axis=0)
        cut = np.flatnonzero(np.any(np.diff(triples[:, :2], axis=0) != 0, axis=1)) + 1
        return {(int(part[0, 0]), int(part[0, 1])): part[:, 2] for part in np.split(triples, cut)}
    key = np.unique(((ucol - c0) * n_rows_u + (urow - r0)) * n_meas + rows)
    unit, meas_of = np.divmod(key, n_meas)
    cut = np.flatnonzero(np.diff(unit)) + 1
    starts = np.r_[0, cut]
    cols, rws = np.divmod(unit[starts], n_rows_u)
    return {(int(c) + c0, int(r) + r0): part for c, r, part in zip(cols, rws, np.split(meas_of, cut))}


def unit_bounds(key: tuple[int, int], unit_cells: int) -> tuple[int, int, int, int]:
    """Inclusive cell bounds (col0, row0, col1, row1) of a unit."""
    c, r = key
    return c * unit_cells, r * unit_cells, (c + 1) * unit_cells - 1, (r + 1) * unit_cells - 1


def unit_result(export: dict[str, Any], key: tuple[int, int], unit_cells: int,
                resolution_m: float) -> dict[str, Any] | None:
    """A unit mapper's export (clipped to its unit) as the merge takes it: its box
    in cells and its layers. None when it visited nothing."""
    layers = {k: v for k, v in export.items() if isinstance(v, np.ndarray)}
    occ = layers.get("occupancy")
    if occ is None or occ.size == 0:
        return None
    h, w = occ.shape
    col0 = int(round(export["origin_xy_m"][0] / resolution_m))
    row0 = int(round(export["origin_xy_m"][1] / resolution_m))
    box = (col0, row0, col0 + w - 1, row0 + h - 1)
    uc0, ur0, uc1, ur1 = unit_bounds(key, unit_cells)
    if not (uc0 <= box[0] and ur0 <= box[1] and box[2] <= uc1 and box[3] <= ur1):
        raise RuntimeError(f"unit {key}: its map {box} reaches outside the unit ({uc0}, {ur0}, {uc1}, {ur1})")
    return {"key": key, "box": box, "layers": layers}


def merge_units(parts: list[dict[str, Any] | None], resolution_m: float,
                dtypes: dict[str, Any]) -> tuple[dict[str, np.ndarray], tuple[float, float]]:
    """The single-process layers and origin from the units' `unit_result`s: the box
    of the visited cells is the union of the units' boxes (each unit visits exactly
    the visited cells inside it), cells no unit visited keep `FILL`."""
    done = [p for p in parts if p is not None]
    if not done:
        return {k: np.zeros((0, 0), dtype=dt) for k, dt in dtypes.items()}, (0.0, 0.0)
    boxes = np.array([p["box"] for p in done])
    col0, row0 = int(boxes[:, 0].min()), int(boxes[:, 1].min())
    col1, row1 = int(boxes[:, 2].max()), int(boxes[:, 3].max())
    shape = (row1 - row0 + 1, col1 - col0 + 1)
    out = {k: np.full(shape, FILL[k], dtype=dt) for k, dt in dtypes.items()}
    for p in done:
        c0, r0, c1, r1 = p["box"]
        for k, v in p["layers"].items():
            out[k][r0 - row0:r1 - row0 + 1, c0 - col0:c1 - col0 + 1] = v
    return out, (col0 * resolution_m, row0 * resolution_m)
