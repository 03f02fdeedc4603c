"""Scene files as plain dicts for evaluation: the built-in thesis scenes, a
scene's trajectory as a polyline, and which materials the radar sees through.

This is deliberately independent of the simulator (radarmap.sim): evaluation
only needs the geometry a scene file states (SPEC §4), not a resolved scene.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.errors import SceneError

THESIS_SCENE_DIR = Path(__file__).resolve().parents[1] / "scenes" / "thesis"

# Materials the radar passes (the simulator's non-opaque built-ins); a scene's own
# material is see-through when it says `opaque: false`, or when its transmittance
# is at or above -6 dB (the simulator's rule for new materials).
SEE_THROUGH_BUILTIN = {"air", "paper", "polystyrene", "cloth", "cardboard", "glass", "spruce"}
OPAQUE_BELOW_TRANSMITTANCE_DB = -6.0
DEFAULT_TURN_RATE_DEG_S = 45.0


def thesis_scene_names() -> list[str]:
    """Names of the built-in thesis scenes (scenes/thesis/*.yaml), sorted."""
    return sorted(p.stem for p in THESIS_SCENE_DIR.glob("*.yaml"))


def thesis_scene_path(name: str) -> Path:
    p = THESIS_SCENE_DIR / f"{name}.yaml"
    if not p.is_file():
        raise SceneError(f"thesis scene {name!r}: not built in; expected one of {thesis_scene_names()}")
    return p


def scene_as_dict(scene: Any) -> tuple[dict, Path | None]:
    """(scene dict, directory its relative files are resolved against).

    Accepts a dict, a path to a YAML file, a built-in thesis scene name, or YAML text."""
    import yaml

    if isinstance(scene, dict):
        return scene, None
    if isinstance(scene, Path) or (isinstance(scene, str) and "\n" not in scene):
        s = str(scene)
        p = Path(s)
        if not p.is_file() and (THESIS_SCENE_DIR / f"{s}.yaml").is_file():
            p = THESIS_SCENE_DIR / f"{s}.yaml"
        if p.is_file():
            from radarmap.yamlio import read_yaml

            d = read_yaml(p, error=SceneError)
            if not isinstance(d, dict):
                raise SceneError(f"{p}: {type(d).__name__} document, expected a YAML mapping (SPEC §4)")
            return d, p.parent
        if isinstance(scene, Path) or s.endswith((".yaml", ".yml")):
            raise SceneError(f"{p}: scene file does not exist; expected a SPEC §4 YAML file")
    try:
        d = yaml.safe_load(str(scene))
    except yaml.YAMLError as exc:
        raise SceneError(f"scene: malformed YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(d, dict):
        raise SceneError(f"scene {str(scene)[:40]!r}: not a file, built-in name or YAML mapping")
    return d, None


def see_through_materials(scene: dict) -> set[str]:
    """Material names of `scene` the radar can look through."""
    names = set(SEE_THROUGH_BUILTIN)
    for name, spec in (scene.get("materials") or {}).items():
        spec = spec or {}
        if "opaque" in spec:
            see = not bool(spec["opaque"])
        elif "transmittance_db" in spec:
            see = float(spec["transmittance_db"]) >= OPAQUE_BELOW_TRANSMITTANCE_DB
        else:
            see = name in SEE_THROUGH_BUILTIN
        (names.add if see else names.discard)(name)
    return names


def wall_segments_of(scene: dict) -> list[tuple[np.ndarray, np.ndarray, str, float]]:
    """Every straight piece of every wall: (a_xy, b_xy, material, thickness_m)."""
    out = []
    for i, w in enumerate(scene.get("walls") or []):
        try:
            pts = np.asarray(w["points"], dtype=np.float64).reshape(-1, 2)
        except (KeyError, ValueError, TypeError):
            raise SceneError(f"walls[{i}].points: {w.get('points') if isinstance(w, dict) else w!r}, "
                             "expected a list of [x, y] pairs") from None
        if len(pts) < 2:
            raise SceneError(f"walls[{i}].points: {len(pts)} point(s), expected at least 2")
        if w.get("closed", False) and len(pts) > 2:
            pts = np.vstack([pts, pts[:1]])
        material = str(w.get("material", "brick"))
        thickness_m = float(w.get("thickness", 0.1))
        for a, b in zip(pts[:-1], pts[1:]):
            if np.hypot(*(b - a)) > 1e-9:
                out.append((a, b, material, thickness_m))
    return out


def _csv_rows(path: Path) -> np.ndarray:
    rows = []
    for k, line in enumerate(path.read_text().splitlines()):
        parts = [p.strip() for p in line.split(",")]
        if not line.strip():
            continue
        try:
            rows.append([float(v) for v in parts[:4]])
        except ValueError:
            if rows or k > 0:
                raise SceneError(f"{path}: line {k + 1} {line!r}, expected numbers t,x,y,theta") from None
    if not rows:
        raise SceneError(f"{path}: no rows, expected t,x,y,theta samples")
    return np.asarray(rows, dtype=np.float64)


def scene_trajectory(scene: dict, base_dir: Path | None = None) -> np.ndarray:
    """The scene's robot path as (N, 4) rows t_s, x_m, y_m, theta_rad.

    Waypoints are driven as the simulator does (turn on the spot at
    `turn_rate_deg_s`, then drive at `speed`); a file or inline `rows` is
    returned as given."""
    traj = ((scene.get("robot") or {}).get("trajectory")) or {}
    if "rows" in traj:
        return np.asarray(traj["rows"], dtype=np.float64).reshape(-1, 4)
    if "file" in traj:
        p = Path(traj["file"])
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise SceneError(f"robot.trajectory.file: {traj['file']!r} not found (looked in {p})")
        return _csv_rows(p)
    wps = traj.get("waypoints")
    if not wps:
        return np.zeros((1, 4))
    pts = [list(map(float, p)) for p in wps]
    if traj.get("loop") and len(pts) > 1:
        pts.append(pts[0])
    speed = float(traj.get("speed", 1.0))
    turn = math.radians(float(traj.get("turn_rate_deg_s", DEFAULT_TURN_RATE_DEG_S)))
    legs = [(a, b) for a, b in zip(pts[:-1], pts[1:]) if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-9]
    heading = math.radians(traj["start_heading_deg"]) if "start_heading_deg" in traj else (
        math.atan2(legs[0][1][1] - legs[0][0][1], legs[0][1][0] - legs[0][0][0]) if legs else 0.0)
    t = 0.0
    rows = [[t, pts[0][0], pts[0][1], heading]]
    for a, b in legs:
        target = math.atan2(b[1] - a[1], b[0] - a[0])
        delta = (target - heading + math.pi) % (2 * math.pi) - math.pi
        if abs(delta) > 1e-9:
            t += abs(delta) / turn
            heading += delta
            rows.append([t, a[0], a[1], heading])
        t += math.hypot(b[0] - a[0], b[1] - a[1]) / speed
        rows.append([t, b[0], b[1], heading])
    return np.asarray(rows, dtype=np.float64)


def scene_trajectory_xy_m(scene: dict, base_dir: Path | None = None) -> np.ndarray:
    return scene_trajectory(scene, base_dir)[:, 1:3]
