"""Ground truth of a scene file: its walls rasterized into an eval `Grid`.

- occupied (p = 1): every cell whose centre lies within thickness/2 of a wall
  piece, and at least the cells the piece's centre line passes through (so a
  1 cm glass pane still occupies one cell). Thickness is drawn centred on the
  polyline.
- free (p = 0): cells the robot could see. Chosen as ray-cast visibility
  rather than "inside the bounding box": from poses every `pose_step_m` along
  the trajectory (and at every turn), rays in all directions (360°, so the
  same truth serves fixed and sweeping sensors) up to `visible_range_m` stop
  at the first wall of any material; the union of those visibility polygons,
  minus the walls, is free. Space the robot could not see (behind walls,
  outside the building) stays unknown, so a map is not blamed for it.
- unknown (p = 0.5, known False): everything else.

The grid covers the walls and the trajectory plus `margin_m` (5 m by default,
so echoes just outside glass facades still land on it).

`behind_see_through` marks cells seen only through see-through walls (glass,
wooden doors: rays continue through them and stop at the first opaque wall):
where the thesis saw echoes through glass doors and closed doors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from radarmap.errors import SceneError
from radarmap.eval.grid import Grid

DEFAULT_VISIBLE_RANGE_M = 25.0  # the Table 4.1 configuration's measurable range
# The robot's path is read off the compiled scene's robot_pose(t) at this step:
# fine enough that every turn on the spot (≥ 0.1 s in practice) shows as a
# standstill, whose position is the corner exactly.
PATH_STEP_S = 0.01
# The simulator's non-opaque built-in materials (crates/radarmap-sim materials.rs)
# and its rule for a new material: see-through from -6 dB transmittance up. The
# compiled scene does not expose its material table, so this is stated here.
SEE_THROUGH_BUILTIN = {"air", "paper", "polystyrene", "cloth", "cardboard", "glass", "spruce"}
OPAQUE_BELOW_TRANSMITTANCE_DB = -6.0


@dataclass
class SceneTruth:
    grid: Grid                      # occupied walls, free visible floor, unknown elsewhere
    walls: np.ndarray               # bool [row, col]: wall cells
    visible: np.ndarray             # bool: seen directly from the trajectory (walls excluded)
    behind_see_through: np.ndarray  # bool: seen only through see-through walls
    trajectory: np.ndarray          # (N, 4) t_s, x_m, y_m, theta_rad
    scene: dict
    material_masks: dict            # material name -> bool mask of its wall cells


def load_truth_scene(scene: Any) -> tuple[Any, dict]:
    """(compiled scene, its YAML mapping) of a compiled Scene, a dict, a scene
    file or built-in name (radarmap.scenes), or YAML text."""
    import os

    import yaml

    from radarmap import _core, sim
    from radarmap.scenes import resolve_scene_path

    if isinstance(scene, _core.Scene):
        return scene, {}
    if isinstance(scene, dict):
        return sim.load_scene(scene), scene
    if isinstance(scene, os.PathLike) or (isinstance(scene, str) and "\n" not in scene):
        path = resolve_scene_path(scene)
        return sim.load_scene(path), yaml.safe_load(path.read_text()) or {}
    compiled = sim.load_scene(str(scene))
    return compiled, yaml.safe_load(str(scene))


def see_through_materials(scene_dict: dict) -> set[str]:
    """Material names the radar can look through: the simulator's rule (an
    override of a built-in keeps its opacity unless it says `opaque`)."""
    names = set(SEE_THROUGH_BUILTIN)
    for name, spec in (scene_dict.get("materials") or {}).items():
        spec = spec or {}
        if "opaque" in spec:
            see = not bool(spec["opaque"])
        elif name in _BUILTIN_MATERIALS:
            see = name in SEE_THROUGH_BUILTIN
        else:
            see = float(spec.get("transmittance_db", -np.inf)) >= OPAQUE_BELOW_TRANSMITTANCE_DB
        (names.add if see else names.discard)(name)
    return names


_BUILTIN_MATERIALS = SEE_THROUGH_BUILTIN | {"aluminium", "ytong", "brick", "concrete", "metal"}


def wall_segments(scene: Any) -> list[tuple[np.ndarray, np.ndarray, str, float]]:
    """Every straight piece of every wall of a compiled scene: (a_xy, b_xy, material, thickness_m)."""
    out = []
    for w in scene.walls():
        pts = np.asarray(w["points"], dtype=np.float64).reshape(-1, 2)
        if w["closed"] and len(pts) > 2:
            pts = np.vstack([pts, pts[:1]])
        for a, b in zip(pts[:-1], pts[1:]):
            if np.hypot(*(b - a)) > 1e-9:
                out.append((a, b, str(w["material"]), float(w["thickness_m"])))
    return out


def robot_path(scene: Any, step_s: float = PATH_STEP_S) -> np.ndarray:
    """The robot's path as (N, 4) rows t_s, x_m, y_m, theta_rad at its corners:
    the start, every place it stands (turns on the spot), every change of
    direction while moving, and the end."""
    duration_s = float(scene.duration_s)
    t = np.append(np.arange(0.0, duration_s, step_s), duration_s + 1.0)  # past the end: the exact last pose
    poses = np.array([scene.robot_pose(float(ti)) for ti in t], dtype=np.float64).reshape(-1, 3)
    xy = poses[:, :2]
    step = np.diff(xy, axis=0)
    moving = np.hypot(step[:, 0], step[:, 1]) > 0
    keep = np.zeros(len(t), dtype=bool)
    keep[[0, -1]] = True
    keep[:-1] |= ~moving  # standing: a turn's corner
    heading = np.arctan2(step[:, 1], step[:, 0])
    idx = np.flatnonzero(moving)
    turn = np.abs(np.remainder(np.diff(heading[idx]) + np.pi, 2 * np.pi) - np.pi) > 1e-6
    keep[idx[1:][turn]] = True  # the sample where a moving robot changes direction
    rows = np.column_stack([t, poses])[keep]
    rows[-1, 0] = duration_s
    # Of a run of rows at one place (a turn on the spot) keep the first and the
    # last: the last is when the robot sets off again, with its new heading.
    eq = np.all(rows[1:, 1:3] == rows[:-1, 1:3], axis=1)
    inner = np.zeros(len(rows), dtype=bool)
    inner[1:-1] = eq[:-1] & eq[1:]
    return rows[~inner]


def _grid_frame(segs, traj_xy: np.ndarray, resolution_m: float, margin_m: float):
    pts = [traj_xy] + [np.vstack([a, b]) for a, b, _, _ in segs]
    allp = np.vstack(pts)
    lo = np.floor((allp.min(axis=0) - margin_m) / resolution_m) * resolution_m
    hi = allp.max(axis=0) + margin_m
    cols, rows = np.ceil((hi - lo) / resolution_m).astype(int)
    return (float(lo[0]), float(lo[1])), int(rows), int(cols)


def rasterize_walls(segs, origin_xy_m, shape, resolution_m: float) -> np.ndarray:
    """Bool [row, col] of wall cells (by thickness, at least the centre line's cells)."""
    rows, cols = shape
    mask = np.zeros(shape, dtype=bool)
    ox, oy = origin_xy_m
    for a, b, _, thickness_m in segs:
        half = max(thickness_m / 2.0, 0.0)
        # centre line, sampled at a quarter cell: no cell on it is skipped
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / (resolution_m / 4))) + 1)
        s = np.linspace(0.0, 1.0, n)
        c = np.floor((a[0] + s * (b[0] - a[0]) - ox) / resolution_m).astype(int)
        r = np.floor((a[1] + s * (b[1] - a[1]) - oy) / resolution_m).astype(int)
        ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        mask[r[ok], c[ok]] = True
        # cells whose centre is within half the thickness of the piece
        c0 = max(0, int(np.floor((min(a[0], b[0]) - half - ox) / resolution_m)))
        c1 = min(cols, int(np.ceil((max(a[0], b[0]) + half - ox) / resolution_m)) + 1)
        r0 = max(0, int(np.floor((min(a[1], b[1]) - half - oy) / resolution_m)))
        r1 = min(rows, int(np.ceil((max(a[1], b[1]) + half - oy) / resolution_m)) + 1)
        if c1 <= c0 or r1 <= r0:
            continue
        x = ox + (np.arange(c0, c1) + 0.5) * resolution_m
        y = oy + (np.arange(r0, r1) + 0.5) * resolution_m
        X, Y = np.meshgrid(x, y)
        d = b - a
        u = np.clip(((X - a[0]) * d[0] + (Y - a[1]) * d[1]) / float(d @ d), 0.0, 1.0)
        dist = np.hypot(X - (a[0] + u * d[0]), Y - (a[1] + u * d[1]))
        mask[r0:r1, c0:c1] |= _within_half_open(dist, half, _signed_offset(X, Y, a, d))
    return mask


def _signed_offset(X: np.ndarray, Y: np.ndarray, a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Offset (m) of each point from the line through `a` along `d`, on a normal
    that points the same way for a piece and its reverse (+y, or +x if vertical)."""
    n = np.array([-d[1], d[0]]) / float(np.hypot(*d))
    if n[1] < 0 or (n[1] == 0 and n[0] < 0):
        n = -n
    return (X - a[0]) * n[0] + (Y - a[1]) * n[1]


def _within_half_open(dist: np.ndarray, half: float, offset: np.ndarray) -> np.ndarray:
    """Cell centres inside the wall's band, a half-open interval [−half, half):
    a face through a row of centres (an axis-aligned wall whose half-thickness is
    an odd number of half cells) takes that row on one side only. Closed on both
    sides, a 0.5 m wall on 0.1 m cells was six cells thick along the axes and five
    on average when rotated, and a building scored differently in another frame."""
    tie = np.abs(dist - half) <= 1e-9
    return (dist < half - 1e-9) | (tie & (offset < 0))


def _ray_hits(origin: np.ndarray, angles: np.ndarray, A: np.ndarray, B: np.ndarray,
              max_range_m: float) -> np.ndarray:
    """Distance along each ray to the first of the segments A→B (max_range_m if none)."""
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ex, ey = (B - A)[:, 0][None, :], (B - A)[:, 1][None, :]
    wx, wy = (A[:, 0] - origin[0])[None, :], (A[:, 1] - origin[1])[None, :]
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / den      # along the ray
        u = (wx * dy - wy * dx) / den      # along the segment
    ok = (np.abs(den) > 1e-12) & (t > 1e-6) & (u >= 0.0) & (u <= 1.0)
    t = np.where(ok, t, np.inf)
    return np.minimum(t.min(axis=1) if t.shape[1] else np.full(len(angles), np.inf), max_range_m)


def _fill_polygon(mask: np.ndarray, origin_xy_m, resolution_m: float, centre, hits_m, angles) -> None:
    """OR the visibility polygon (ray end points round `centre`) into `mask` (PIL fill: fast)."""
    from PIL import Image, ImageDraw

    rows, cols = mask.shape
    # pixel coordinates: x = column, y = row (row 0 at the bottom, as the arrays)
    px = (centre[0] + hits_m * np.cos(angles) - origin_xy_m[0]) / resolution_m - 0.5
    py = (centre[1] + hits_m * np.sin(angles) - origin_xy_m[1]) / resolution_m - 0.5
    im = Image.new("1", (cols, rows), 0)
    ImageDraw.Draw(im).polygon(list(zip(px.tolist(), py.tolist())), fill=1)
    mask |= np.asarray(im, dtype=bool)


def _sample_poses(traj: np.ndarray, step_m: float) -> np.ndarray:
    """Trajectory positions every `step_m` along the path plus every vertex."""
    xy = traj[:, 1:3]
    out = [xy[:1]]
    for p, q in zip(xy[:-1], xy[1:]):
        L = float(np.hypot(*(q - p)))
        n = max(1, int(np.ceil(L / step_m)))
        out.append(p + np.linspace(0, 1, n + 1)[1:, None] * (q - p))
    pts = np.vstack(out)
    # drop near-duplicates (turns on the spot)
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-3
    return pts[keep]


def scene_truth(scene: Any, *, resolution_m: float = 0.1, margin_m: float = 5.0,
                visible_range_m: float = DEFAULT_VISIBLE_RANGE_M, pose_step_m: float = 0.5,
                n_rays: int | None = None) -> SceneTruth:
    """Truth of a scene (compiled Scene, dict, scene file, built-in name or YAML text)."""
    compiled, d = load_truth_scene(scene)
    segs = wall_segments(compiled)
    if not segs:
        raise SceneError(f"scene {compiled.name!r} walls: none, expected at least one wall for a truth map")
    if not resolution_m > 0:
        raise SceneError(f"resolution_m: {resolution_m}, expected > 0")
    traj = robot_path(compiled)
    origin, rows, cols = _grid_frame(segs, traj[:, 1:3], resolution_m, margin_m)
    walls = rasterize_walls(segs, origin, (rows, cols), resolution_m)
    material_masks = {m: rasterize_walls([s for s in segs if s[2] == m], origin, (rows, cols), resolution_m)
                      for m in sorted({s[2] for s in segs})}

    see = see_through_materials(d)
    A_all = np.array([s[0] for s in segs])
    B_all = np.array([s[1] for s in segs])
    opaque = np.array([s[2] not in see for s in segs])
    # enough rays that neighbours are at most a cell apart at the visible range
    n = n_rays or int(np.ceil(2 * np.pi * visible_range_m / resolution_m))
    angles = np.linspace(-np.pi, np.pi, n, endpoint=False)
    direct = np.zeros((rows, cols), dtype=bool)
    through = np.zeros((rows, cols), dtype=bool)
    for p in _sample_poses(traj, pose_step_m):
        h1 = _ray_hits(p, angles, A_all, B_all, visible_range_m)
        _fill_polygon(direct, origin, resolution_m, p, h1, angles)
        if opaque.any() and not opaque.all():
            h2 = _ray_hits(p, angles, A_all[opaque], B_all[opaque], visible_range_m)
            _fill_polygon(through, origin, resolution_m, p, h2, angles)
    visible = direct & ~walls
    behind = through & ~direct & ~walls
    p_o = np.full((rows, cols), 0.5)
    p_o[visible] = 0.0
    p_o[walls] = 1.0
    grid = Grid(p_o, walls | visible, origin, resolution_m)
    return SceneTruth(grid=grid, walls=walls, visible=visible, behind_see_through=behind,
                      trajectory=traj, scene=d, material_masks=material_masks)


def scene_truth_grid(scene: Any, **kwargs: Any) -> Grid:
    """Just the truth `Grid` of `scene_truth`."""
    return scene_truth(scene, **kwargs).grid
