"""Wall segments fitted to an occupancy grid: a wall map, not only a grid.

    walls = extract_walls(m)                 # list[WallSegment], longest first
    write_walls_geojson(outdir / "walls.geojson", walls)
    read_walls_geojson(outdir / "walls.geojson") == walls

Method (cell centres in the world frame, docs/conventions.md):
1. occupied cells = known and p(O) ≥ `occupied_thresh`;
2. their centre line: the ridge of the distance transform inside the occupied
   region (walls up to two cells thick keep every cell; a radar's thick, blurred
   wall keeps its middle instead of giving a stack of parallel strips);
3. groups = connected components (8-connected) of occupied cells, bridged
   across gaps up to `max_gap_m`;
4. split: a group is fitted by total least squares (PCA); while a piece has a
   cell farther than `tolerance_m` from its line (or an RMS above it), it is cut
   in two where the cut lowers the summed squared residual most (cuts ordered
   along the line's axis and across it), and it is cut at gaps > `max_gap_m`;
5. merge: neighbouring pieces (cells within `max_gap_m` + one cell) whose union
   still fits within `tolerance_m` and has no gap > `max_gap_m` are joined,
   best union fit first, until nothing joins;
6. pieces shorter than `min_length_m` are dropped; each normal points to the
   side where a march away from the wall first meets known free cells.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy import ndimage, spatial

from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData
from radarmap.sinks.atomic import write_text

DEFAULT_OCCUPIED_THRESH = 0.65
TOLERANCE_CELLS = 1.5
MIN_LENGTH_CELLS = 5.0
MAX_GAP_CELLS = 3.0
RIDGE_SIGMA_CELLS = 1.0  # smoothing of p(O) before its ridge (the walls' centre line) is taken
FREE_BELOW = 0.5  # a known cell with p(O) below this counts as seen free
NORMAL_MARCH_CELLS = 64  # how far the free-side test looks past a wall's centre line
CRS_NOTE = (
    "local Cartesian map frame (the map's world frame): metres, x east/forward, y left/north, "
    "not WGS 84; coordinates are [x, y]"
)
GEOJSON_GENERATOR = "radarmap walls"


@dataclass(frozen=True)
class WallSegment:
    """One fitted wall in world metres. `normal_xy` is a unit vector towards the
    side the map saw as free (either side when the map cannot tell);
    `support_cells` counts the wall cells the segment explains; `rms_m` is their
    RMS distance from the line."""

    start_xy_m: tuple[float, float]
    end_xy_m: tuple[float, float]
    normal_xy: tuple[float, float]
    length_m: float
    support_cells: int
    rms_m: float


class _Fit(NamedTuple):
    """A TLS line through `pts` (n, 2): centre, unit direction, along/across coordinates."""

    pts: np.ndarray
    centre: np.ndarray
    dir_xy: np.ndarray
    along_m: np.ndarray
    across_m: np.ndarray

    @property
    def rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.across_m**2)))

    @property
    def max_m(self) -> float:
        return float(np.max(np.abs(self.across_m)))


# -- line fitting ------------------------------------------------------------------
def _fit(pts: np.ndarray) -> _Fit:
    centre = pts.mean(axis=0)
    q = pts - centre
    _, vecs = np.linalg.eigh(q.T @ q)  # ascending: vecs[:, 1] is the major axis
    d = vecs[:, 1]
    if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
        d = -d  # canonical direction: towards +x (or +y for a vertical line)
    normal = np.array([-d[1], d[0]])
    return _Fit(pts, centre, d, q @ d, q @ normal)


def _fits_tolerance(f: _Fit, tolerance_m: float) -> bool:
    return f.max_m <= tolerance_m and f.rms_m <= tolerance_m


def _cut_at_gaps(f: _Fit, max_step_m: float) -> list[np.ndarray]:
    """The cells of `f` in runs along its line whose steps are at most `max_step_m`."""
    order = np.argsort(f.along_m, kind="stable")
    cuts = np.flatnonzero(np.diff(f.along_m[order]) > max_step_m) + 1
    return [f.pts[idx] for idx in np.split(order, cuts)]


def _best_cut(f: _Fit) -> tuple[np.ndarray, np.ndarray]:
    """Two parts of `f` whose separate TLS fits leave the least squared residual;
    cuts are tried in the order along the line and across it."""
    q = f.pts - f.centre
    best = (math.inf, None, 0)
    for axis in (f.dir_xy, np.array([-f.dir_xy[1], f.dir_xy[0]])):
        order = np.argsort(q @ axis, kind="stable")
        t = (q @ axis)[order]
        # cut after sorted position k: cells [0, k] and [k + 1, n)
        sse = _prefix_sse(q[order])[:-1] + _prefix_sse(q[order][::-1])[::-1][1:]
        valid = np.flatnonzero(np.diff(t) > 1e-9)
        if valid.size:
            k = int(valid[np.argmin(sse[valid])])
            if sse[k] < best[0]:
                best = (float(sse[k]), order, k + 1)
    order, k = best[1], best[2]
    if order is None:  # every cell on one spot: cannot happen for a set failing the tolerance
        order, k = np.arange(len(f.pts)), len(f.pts) // 2
    return f.pts[order[:k]], f.pts[order[k:]]


def _prefix_sse(q: np.ndarray) -> np.ndarray:
    """Squared TLS residual of q[:k + 1] for every k (smallest eigenvalue × count)."""
    n = np.arange(1, len(q) + 1, dtype=np.float64)
    mx, my = np.cumsum(q[:, 0]) / n, np.cumsum(q[:, 1]) / n
    a = np.cumsum(q[:, 0] ** 2) / n - mx**2
    c = np.cumsum(q[:, 1] ** 2) / n - my**2
    b = np.cumsum(q[:, 0] * q[:, 1]) / n - mx * my
    lam_min = 0.5 * (a + c) - np.sqrt(0.25 * (a - c) ** 2 + b**2)
    return n * np.clip(lam_min, 0.0, None)


def _split(pts: np.ndarray, tolerance_m: float, max_step_m: float) -> list[_Fit]:
    """Recursive split of one group's cells into pieces that each fit one line."""
    out, stack = [], [pts]
    while stack:
        p = stack.pop()
        if len(p) < 2:
            continue  # a lone cell says nothing about a direction
        f = _fit(p)
        runs = _cut_at_gaps(f, max_step_m)
        if len(runs) > 1:
            stack.extend(runs)
        elif _fits_tolerance(f, tolerance_m):
            out.append(f)
        else:
            stack.extend(_best_cut(f))
    return out


def _merge(fits: list[_Fit], tolerance_m: float, max_step_m: float, near_m: float) -> list[_Fit]:
    """Join neighbouring pieces whose union is still one line, best union first,
    until nothing joins (a pair is tried again only after one of them grew)."""
    fresh = [True] * len(fits)
    while len(fits) > 1 and any(fresh):
        joined = []
        for i, j in _neighbour_pairs(fits, near_m):
            if fresh[i] or fresh[j]:
                u = _fit(np.concatenate([fits[i].pts, fits[j].pts]))
                if _fits_tolerance(u, tolerance_m) and len(_cut_at_gaps(u, max_step_m)) == 1:
                    joined.append((u.rms_m, i, j, u))
        used: set[int] = set()
        grown = []
        for _, i, j, u in sorted(joined, key=lambda r: r[:3]):
            if i not in used and j not in used:
                used.update((i, j))
                grown.append(u)
        kept = [k for k in range(len(fits)) if k not in used]
        fits = grown + [fits[k] for k in kept]
        fresh = [True] * len(grown) + [False] * len(kept)
    return fits


def _neighbour_pairs(fits: list[_Fit], near_m: float) -> list[tuple[int, int]]:
    """Index pairs (i < j) of fits with cells closer than `near_m`."""
    owner = np.concatenate([np.full(len(f.pts), i) for i, f in enumerate(fits)])
    tree = spatial.cKDTree(np.concatenate([f.pts for f in fits]))
    cell_pairs = tree.query_pairs(near_m, output_type="ndarray")
    if not len(cell_pairs):
        return []
    pairs = np.sort(owner[cell_pairs], axis=1)
    pairs = np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)
    return [(int(i), int(j)) for i, j in pairs]


# -- the grid --------------------------------------------------------------------
def _grid(m: MapData, occupied_thresh: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p(O) with unknown cells at 0.5, the wall-cell mask and the seen-free mask."""
    occ = np.asarray(m.occupancy, dtype=np.float64)
    if occ.ndim != 2:
        raise InputError(f"occupancy: shape {occ.shape} is invalid (expected 2-D [row, col])")
    known = m.layers.get("known")
    known = np.ones(occ.shape, bool) if known is None else np.asarray(known, dtype=bool)
    if known.shape != occ.shape:
        raise InputError(f"known: shape {known.shape} is invalid (expected {occ.shape})")
    p = np.where(known, np.clip(np.nan_to_num(occ, nan=0.5), 0.0, 1.0), 0.5)
    return p, known & (p >= occupied_thresh), known & (p < FREE_BELOW)


def _centre_line(p: np.ndarray, occupied: np.ndarray) -> np.ndarray:
    """Wall cells on a ridge of their p(O) (other cells 0) smoothed by
    RIDGE_SIGMA_CELLS: the smoothed evidence curves down across the wall (most negative Hessian eigenvalue < 0) and
    the cell is not below its neighbours one cell away along that direction
    (non-maximum suppression). A wall one or two cells thick keeps every cell; a
    thick, blurred wall keeps the middle where the map is surest."""
    evidence = np.where(occupied, p, 0.0)  # free and unknown surroundings must not shift the ridge
    smooth = ndimage.gaussian_filter(evidence, RIDGE_SIGMA_CELLS, mode="constant")
    rows, cols = np.nonzero(occupied)
    a, c, b = (ndimage.gaussian_filter(evidence, RIDGE_SIGMA_CELLS, order=o, mode="constant")[rows, cols]
               for o in ((2, 0), (0, 2), (1, 1)))  # d²/drow², d²/dcol², d²/drow dcol
    lam = 0.5 * (a + c) - np.hypot(0.5 * (a - c), b)
    v1, v2 = np.stack([b, lam - a]), np.stack([lam - c, b])  # eigenvectors (row, col) of lam
    v = np.where(np.hypot(*v1) >= np.hypot(*v2), v1, v2)
    v = v / np.maximum(np.hypot(*v), 1e-300)
    here = smooth[rows, cols]
    ahead = ndimage.map_coordinates(smooth, [rows + v[0], cols + v[1]], order=1, mode="constant")
    behind = ndimage.map_coordinates(smooth, [rows - v[0], cols - v[1]], order=1, mode="constant")
    keep = (lam < 0) & (here >= np.maximum(ahead, behind) - 1e-9)
    out = np.zeros_like(occupied)
    out[rows[keep], cols[keep]] = True
    return out


def _groups(m: MapData, occupied: np.ndarray, centre: np.ndarray, max_gap_m: float) -> list[np.ndarray]:
    """Centre-line cell centres (n, 2) in metres, one array per component of the
    occupied cells bridged across gaps up to `max_gap_m`."""
    bridge_cells = int(math.ceil(max_gap_m / m.resolution_m / 2.0 - 1e-9))
    grown = ndimage.binary_dilation(occupied, np.ones((3, 3), bool), iterations=bridge_cells) if bridge_cells else occupied
    labels, _ = ndimage.label(grown, structure=np.ones((3, 3), bool))
    rows, cols = np.nonzero(centre)
    lab = labels[rows, cols]
    order = np.argsort(lab, kind="stable")
    x0, y0 = m.origin_xy_m
    xy = np.column_stack([x0 + (cols + 0.5) * m.resolution_m, y0 + (rows + 0.5) * m.resolution_m])[order]
    _, starts = np.unique(lab[order], return_index=True)
    return [g for g in np.split(xy, starts[1:]) if len(g)]


def _free_side_normal(m: MapData, f: _Fit, occupied: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The fit's normal towards the side where marching away from the wall cells
    first leaves the occupied region into known free cells more often."""
    n = np.array([-f.dir_xy[1], f.dir_xy[0]])
    h, w = occupied.shape
    steps = np.arange(1, NORMAL_MARCH_CELLS + 1) * m.resolution_m
    votes = []
    for side in (1.0, -1.0):
        p = f.pts[:, None, :] + side * steps[None, :, None] * n  # (cells, steps, 2)
        col = np.floor((p[..., 0] - m.origin_xy_m[0]) / m.resolution_m).astype(int)
        row = np.floor((p[..., 1] - m.origin_xy_m[1]) / m.resolution_m).astype(int)
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        r, c = np.where(inside, row, 0), np.where(inside, col, 0)
        leaves = (inside & ~occupied[r, c]) | ~inside  # first cell past the wall (or off the map)
        first = np.argmax(leaves, axis=1)
        hit = np.take_along_axis(inside & free[r, c], first[:, None], axis=1)[:, 0]
        votes.append(int(np.count_nonzero(hit & leaves.any(axis=1))))
    return n if votes[0] >= votes[1] else -n


def _segment(m: MapData, f: _Fit, occupied: np.ndarray, free: np.ndarray) -> WallSegment:
    """A fit as a WallSegment; the ends cover the outer cells (half a cell past their centres)."""
    half = 0.5 * m.resolution_m
    t0, t1 = float(f.along_m.min()) - half, float(f.along_m.max()) + half
    a, b = f.centre + t0 * f.dir_xy, f.centre + t1 * f.dir_xy
    nx, ny = _free_side_normal(m, f, occupied, free)
    return WallSegment(
        start_xy_m=(float(a[0]), float(a[1])),
        end_xy_m=(float(b[0]), float(b[1])),
        normal_xy=(float(nx), float(ny)),
        length_m=t1 - t0,
        support_cells=int(len(f.pts)),
        rms_m=f.rms_m,
    )


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: {value!r} is invalid (expected a finite number > 0)")
    return v


def extract_walls(
    m: MapData,
    *,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    min_length_m: float | None = None,
    max_gap_m: float | None = None,
    tolerance_m: float | None = None,
) -> list[WallSegment]:
    """Wall segments of the map, longest first (see the module doc for the method).

    A cell is a wall cell when it is known and p(O) ≥ `occupied_thresh` (0.65,
    map_server's occupied threshold). Defaults follow the cell size `res`:
    `tolerance_m` = 1.5·res (largest distance, and largest RMS, of a segment's
    cells from its line), `min_length_m` = 5·res (shorter segments are dropped;
    a run of n cells is n cells long), `max_gap_m` = 3·res (longest empty stretch
    a wall bridges). Returns [] for a map without wall cells."""
    res = _positive("resolution_m", m.resolution_m)
    if not (0.0 < float(occupied_thresh) <= 1.0):
        raise InputError(f"occupied_thresh: {occupied_thresh!r} is invalid (expected 0 < p ≤ 1)")
    tol = _positive("tolerance_m", TOLERANCE_CELLS * res if tolerance_m is None else tolerance_m)
    min_len = _positive("min_length_m", MIN_LENGTH_CELLS * res if min_length_m is None else min_length_m)
    gap = _positive("max_gap_m", MAX_GAP_CELLS * res if max_gap_m is None else max_gap_m)
    p, occupied, free = _grid(m, float(occupied_thresh))
    if not occupied.any():
        return []
    max_step_m = gap + res  # centres one gap apart along the line
    groups = _groups(m, occupied, _centre_line(p, occupied), gap)
    pieces = [f for g in groups for f in _split(g, tol, max_step_m)]
    fits = _merge(pieces, tol, max_step_m, near_m=max_step_m + 0.5 * res)
    walls = [_segment(m, f, occupied, free) for f in fits]
    walls = [w for w in walls if w.length_m >= min_len - 1e-9]
    return sorted(walls, key=lambda w: (-w.length_m, w.start_xy_m, w.end_xy_m))


# -- GeoJSON -------------------------------------------------------------------------
def walls_geojson(walls: list[WallSegment], *, crs_note: str = CRS_NOTE) -> dict:
    """The walls as a GeoJSON FeatureCollection (a dict) in the map's world frame."""
    features = [
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": [list(w.start_xy_m), list(w.end_xy_m)]},
            "properties": {
                "length_m": w.length_m,
                "normal_xy": list(w.normal_xy),
                "support_cells": w.support_cells,
                "rms_m": w.rms_m,
            },
        }
        for w in walls
    ]
    return {
        "type": "FeatureCollection",
        "properties": {"crs": crs_note, "units": "m", "generator": GEOJSON_GENERATOR},
        "features": features,
    }


def write_walls_geojson(path: str | Path, walls: list[WallSegment], *, crs_note: str = CRS_NOTE) -> Path:
    """Write the walls as GeoJSON (atomically); returns the path."""
    return write_text(path, json.dumps(walls_geojson(walls, crs_note=crs_note), indent=1) + "\n")
