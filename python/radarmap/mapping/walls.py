"""Wall segments fitted to an occupancy grid: a wall map, not only a grid.

    walls = extract_walls(m)                 # list[WallSegment], longest first
    write_walls_geojson(outdir / "walls.geojson", walls)
    read_walls_geojson(outdir / "walls.geojson") == walls

Method (cell centres in the world frame, docs/conventions.md):
1. wall cells = known and p(O) ≥ `occupied_thresh`;
2. the cells lines are fitted to: every wall cell where the walls are thin (up
   to four cells thick); inside thicker regions (a radar's blurred wall) only
   the ridge of the smoothed p(O), i.e. the wall's middle, where the map is
   surest, instead of a stack of parallel strips;
3. groups = connected components (8-connected, scipy.ndimage.label) of the wall
   cells, bridged across gaps up to `max_gap_m`;
4. split: each group is fitted by total least squares (PCA on the cell centres);
   while a piece's RMS distance from its line exceeds `tolerance_m`, or a cell
   lies farther than 2·`tolerance_m`, it is cut in two where the cut leaves the
   least summed squared residual (cuts ordered along the line and across it);
   a piece is also cut where its cells leave a gap > `max_gap_m` along the line;
5. merge: neighbouring pieces (cells within `max_gap_m` + 1.5 cells) whose union
   still passes the same test and has no gap are joined, best union first,
   until nothing joins;
6. pieces spanning less than `min_length_m` are dropped; each end is carried on
   over wall cells that continue the line (at most `max_gap_m`: the ridge
   loses a cell or two at corners and at blurred ends); the normal points to
   the side where marching away from the wall first meets known free cells
   (p(O) < 0.5) more often.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy import ndimage, spatial

from radarmap.atomic import write_text
from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData

DEFAULT_OCCUPIED_THRESH = 0.65
TOLERANCE_CELLS = 1.5
MIN_LENGTH_CELLS = 5.0
MAX_GAP_CELLS = 3.0
THIN_DEPTH_CELLS = 2.0  # occupied regions no deeper than this (walls ≤ 4 cells thick) keep every cell
THIN_REACH_CELLS = 2  # ... judged over this many cells around each cell
RIDGE_SIGMA_CELLS = 1.0  # smoothing of p(O) before its ridge (the walls' centre line) is taken
RIDGE_TRUNCATE_SIGMAS = 6.0  # Gaussian kernels this wide: their sums are exact to ~1e-8
DEPTH_EVIDENCE_PER_CELL = 1e-3  # p(O)-equivalent per cell of depth: only breaks ties on flat plateaus
RIDGE_MIN_CURVATURE = 1e-5  # p(O) per cell²: flatter is a plateau, not a ridge
MAX_OFF_LINE_TOLERANCES = 2.0  # no cell of a segment lies farther than this many tolerances from its line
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
    """Total least squares line: the principal axis of the centred points."""
    centre = pts.mean(axis=0)
    q = pts - centre
    _, vecs = np.linalg.eigh(q.T @ q)  # ascending: vecs[:, 1] is the major axis
    d = vecs[:, 1]
    if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
        d = -d  # canonical direction: towards +x (or +y for a vertical line)
    normal = np.array([-d[1], d[0]])
    return _Fit(pts, centre, d, q @ d, q @ normal)


def _fits_tolerance(f: _Fit, tolerance_m: float) -> bool:
    """One line explains the cells: RMS distance ≤ tolerance, none farther than twice it."""
    return f.rms_m <= tolerance_m and f.max_m <= MAX_OFF_LINE_TOLERANCES * tolerance_m


def _cut_at_gaps(f: _Fit, max_step_m: float) -> list[np.ndarray]:
    """The cells of `f` in runs along its line whose steps are at most `max_step_m`."""
    order = np.argsort(f.along_m, kind="stable")
    cuts = np.flatnonzero(np.diff(f.along_m[order]) > max_step_m * (1 + 1e-9)) + 1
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
    """The cells lines are fitted to: every wall cell where the occupied region is
    thin (no cell within THIN_REACH_CELLS lies deeper than THIN_DEPTH_CELLS inside
    it, i.e. walls up to four cells thick), elsewhere only its ridge."""
    depth = ndimage.distance_transform_edt(occupied)
    thick = ndimage.maximum_filter(depth, size=2 * THIN_REACH_CELLS + 1, mode="constant") > THIN_DEPTH_CELLS
    return occupied & (~thick | _ridge(p, depth, occupied & thick))


def _ridge(p: np.ndarray, depth: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Those of `cells` on a ridge of the wall evidence — p(O) plus a little of the
    depth inside the wall (so a flat plateau has its middle as ridge), 0 off the
    wall — smoothed by RIDGE_SIGMA_CELLS: it curves down across the wall (most
    negative Hessian eigenvalue below -RIDGE_MIN_CURVATURE) and the cell is not
    below its neighbours one cell away along that direction (non-maximum
    suppression). A thick, blurred wall keeps its middle, where the map is
    surest, instead of giving a stack of parallel strips."""
    # free and unknown surroundings must not shift the ridge: they count 0
    evidence = np.where(cells, p + DEPTH_EVIDENCE_PER_CELL * depth, 0.0)
    smooth = ndimage.gaussian_filter(evidence, RIDGE_SIGMA_CELLS, mode="constant", truncate=RIDGE_TRUNCATE_SIGMAS)
    rows, cols = np.nonzero(cells)
    a, c, b = (ndimage.gaussian_filter(evidence, RIDGE_SIGMA_CELLS, order=o, mode="constant",
                                       truncate=RIDGE_TRUNCATE_SIGMAS)[rows, cols]
               for o in ((2, 0), (0, 2), (1, 1)))  # d²/drow², d²/dcol², d²/drow dcol
    lam = 0.5 * (a + c) - np.hypot(0.5 * (a - c), b)
    v1, v2 = np.stack([b, lam - a]), np.stack([lam - c, b])  # eigenvectors (row, col) of lam
    v = np.where(np.hypot(*v1) >= np.hypot(*v2), v1, v2)
    v = v / np.maximum(np.hypot(*v), 1e-300)
    here = smooth[rows, cols]
    ahead = ndimage.map_coordinates(smooth, [rows + v[0], cols + v[1]], order=1, mode="constant")
    behind = ndimage.map_coordinates(smooth, [rows - v[0], cols - v[1]], order=1, mode="constant")
    keep = (lam < -RIDGE_MIN_CURVATURE) & (here >= np.maximum(ahead, behind) - 1e-9)
    out = np.zeros_like(cells)
    out[rows[keep], cols[keep]] = True
    return out


def _groups(m: MapData, occupied: np.ndarray, centre: np.ndarray, max_gap_m: float) -> list[np.ndarray]:
    """Centre-line cell centres (n, 2) in metres, one array per component of the
    occupied cells bridged across gaps up to `max_gap_m`."""
    bridge_cells = int(math.ceil(max_gap_m / m.resolution_m / 2.0 - 1e-9))
    grown = occupied
    if bridge_cells:
        grown = ndimage.binary_dilation(occupied, np.ones((3, 3), bool), iterations=bridge_cells)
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


def _reach_m(m: MapData, f: _Fit, occupied: np.ndarray, end_m: float, sign: float, limit_m: float) -> float:
    """How far past a fitted end, along the line, wall cells go on without a break
    (at most `limit_m`): the centre line loses a cell or two at corners and at a
    blurred wall's ends, the occupied cells do not."""
    steps_m = np.arange(1, int(limit_m / m.resolution_m + 1e-9) + 1) * m.resolution_m
    p = f.centre + (end_m + sign * steps_m)[:, None] * f.dir_xy
    col = np.floor((p[:, 0] - m.origin_xy_m[0]) / m.resolution_m).astype(int)
    row = np.floor((p[:, 1] - m.origin_xy_m[1]) / m.resolution_m).astype(int)
    h, w = occupied.shape
    inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    wall = inside & occupied[np.where(inside, row, 0), np.where(inside, col, 0)]
    n = len(wall) if wall.all() else int(np.argmin(wall))
    return float(steps_m[n - 1]) if n else 0.0


def _span_m(m: MapData, f: _Fit, occupied: np.ndarray, limit_m: float) -> tuple[float, float]:
    """Along-line coordinates of the segment's ends: the outer edges of its end cells."""
    lo, hi = float(f.along_m.min()), float(f.along_m.max())
    half = 0.5 * m.resolution_m
    return (lo - _reach_m(m, f, occupied, lo, -1.0, limit_m) - half,
            hi + _reach_m(m, f, occupied, hi, 1.0, limit_m) + half)


def _segment(m: MapData, f: _Fit, span_m: tuple[float, float], occupied: np.ndarray, free: np.ndarray) -> WallSegment:
    """A fit as a WallSegment between the along-line coordinates `span_m`."""
    t0, t1 = span_m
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
    map_server's occupied threshold). The other defaults follow the cell size
    `res` = m.resolution_m:
    - `tolerance_m` = 1.5·res: largest RMS distance of a segment's cells from its
      line; no cell may lie farther than 2·tolerance_m;
    - `min_length_m` = 5·res: segments whose own cells span less are dropped (a
      run of n cells is n cells long);
    - `max_gap_m` = 3·res: the longest stretch without wall cells a wall bridges.
    Returns [] for a map without wall cells."""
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
    fits = [f for f in fits if np.ptp(f.along_m) + res >= min_len - 1e-9]  # long enough on its own cells
    walls = [_segment(m, f, _span_m(m, f, occupied, gap), occupied, free) for f in fits]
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
    """Write the walls as GeoJSON (atomically), one feature per line; returns the path."""
    doc = walls_geojson(walls, crs_note=crs_note)
    head = json.dumps({k: v for k, v in doc.items() if k != "features"}, allow_nan=False)
    lines = ",\n".join(json.dumps(f, allow_nan=False) for f in doc["features"])
    return write_text(path, f'{head[:-1]}, "features": [\n{lines}\n]}}\n')


def read_walls_geojson(path: str | Path) -> list[WallSegment]:
    """Walls back from a file `write_walls_geojson` wrote; InputError (naming the
    file, field, value and what was expected) for anything else."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc}; expected a walls.geojson file)") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not JSON ({exc}; expected a GeoJSON FeatureCollection)") from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: type: {got!r} is invalid (expected 'FeatureCollection')")
    features = doc.get("features")
    if not isinstance(features, list):
        raise InputError(f"{path}: features: {_short(features)} is invalid (expected a list of LineString features)")
    return [_wall_from_feature(path, f"features[{i}]", f) for i, f in enumerate(features)]


def _short(value: object, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _bad(path: Path, field: str, value: object, expected: str) -> InputError:
    return InputError(f"{path}: {field}: {_short(value)} is invalid (expected {expected})")


def _number(path: Path, field: str, value: object, *, minimum: float | None = None) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (minimum is not None and value < minimum):
        raise _bad(path, field, value, "a finite number" + ("" if minimum is None else f" ≥ {minimum:g}"))
    return float(value)


def _pair(path: Path, field: str, value: object) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise _bad(path, field, value, "[x, y]: two numbers")
    return (_number(path, f"{field}[0]", value[0]), _number(path, f"{field}[1]", value[1]))


def _wall_from_feature(path: Path, where: str, feat: object) -> WallSegment:
    """One Feature as a WallSegment, every field checked."""
    if not isinstance(feat, dict) or feat.get("type") != "Feature":
        raise _bad(path, f"{where}.type", feat.get("type") if isinstance(feat, dict) else feat, "'Feature'")
    geom, props = feat.get("geometry"), feat.get("properties")
    if not isinstance(geom, dict) or geom.get("type") != "LineString":
        raise _bad(path, f"{where}.geometry.type", geom.get("type") if isinstance(geom, dict) else geom, "'LineString'")
    coords = geom.get("coordinates")
    if not isinstance(coords, list) or len(coords) != 2:
        raise _bad(path, f"{where}.geometry.coordinates", coords, "two positions [[x0, y0], [x1, y1]] in metres")
    start = _pair(path, f"{where}.geometry.coordinates[0]", coords[0])
    end = _pair(path, f"{where}.geometry.coordinates[1]", coords[1])
    if not isinstance(props, dict):
        raise _bad(path, f"{where}.properties", props, "an object with length_m, normal_xy, support_cells, rms_m")
    for key in ("length_m", "normal_xy", "support_cells", "rms_m"):
        if key not in props:
            raise InputError(f"{path}: {where}.properties.{key}: missing (expected it on every wall)")
    length_m = _number(path, f"{where}.properties.length_m", props["length_m"], minimum=0.0)
    if abs(length_m - math.dist(start, end)) > 1e-6 * max(1.0, length_m):
        raise _bad(path, f"{where}.properties.length_m", props["length_m"],
                   f"the distance between the LineString's ends, {math.dist(start, end):.6g}")
    normal = _pair(path, f"{where}.properties.normal_xy", props["normal_xy"])
    if abs(math.hypot(*normal) - 1.0) > 1e-6:
        raise _bad(path, f"{where}.properties.normal_xy", props["normal_xy"], "a unit vector [nx, ny]")
    cells = props["support_cells"]
    if not isinstance(cells, int) or isinstance(cells, bool) or cells < 0:
        raise _bad(path, f"{where}.properties.support_cells", cells, "a whole number ≥ 0")
    rms_m = _number(path, f"{where}.properties.rms_m", props["rms_m"], minimum=0.0)
    return WallSegment(start, end, normal, length_m, cells, rms_m)
