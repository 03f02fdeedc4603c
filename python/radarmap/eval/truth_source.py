"""Turn whatever `--truth` names into a truth `Grid` and the trajectory that saw it.

Accepted: a scene file or built-in thesis scene name (walls rasterized,
`scene_truth`), a recorded log with laser scans (CARMEN: `lidar_truth_map`,
trajectory = corrected poses), or a map_server `map.yaml` (e.g. written by
`radarmap truth`; its trajectory is the `trajectory.csv` beside it, if any).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.errors import InputError
from radarmap.eval.grid import Grid


@dataclass
class Truth:
    grid: Grid | None              # None: a log with true poses but no laser scans (trajectory metrics only)
    trajectory_xy_m: np.ndarray | None
    kind: str                      # scene | log | map
    extra: dict = field(default_factory=dict)  # e.g. scene_truth's masks
    poses: np.ndarray | None = None  # (N, 4) t_s, x_m, y_m, theta_rad: the truth for trajectory metrics


def _yaml_doc(path: Path) -> dict | None:

    if path.suffix.lower() not in (".yaml", ".yml") or not path.is_file():
        return None
    from radarmap.yamlio import read_yaml

    d = read_yaml(path)
    return d if isinstance(d, dict) else None


def map_to_grid(m: Any) -> Grid:
    """A map (MapData, or anything with occupancy/known layers) → eval Grid."""
    layers = getattr(m, "layers", None)
    if isinstance(m, Grid):
        return m
    if isinstance(layers, dict) and "occupancy" in layers:
        occ = np.asarray(layers["occupancy"], dtype=np.float64)
        known = layers.get("known")
        known = (occ != 0.5) if known is None else np.asarray(known, dtype=bool)
        return Grid(occ, known, tuple(m.origin_xy_m), float(m.resolution_m))
    if isinstance(m, dict) and "occupancy" in m:
        occ = np.asarray(m["occupancy"], dtype=np.float64)
        known = m.get("known")
        return Grid(occ, (occ != 0.5) if known is None else known, m["origin_xy_m"], m["resolution_m"])
    from radarmap.eval.grid import as_grid

    return as_grid(m)


def map_trajectory_xy_m(m: Any) -> np.ndarray | None:
    """The trajectory a map file carries (overlays or npz metadata), if any."""
    for holder in (getattr(m, "overlays", None), getattr(m, "layers", None), getattr(m, "metadata", None),
                   m if isinstance(m, dict) else None):
        if isinstance(holder, dict):
            for key in ("trajectory_xy_m", "trajectory"):
                v = holder.get(key)
                if v is not None:
                    a = np.asarray(v, dtype=np.float64)
                    if a.ndim == 2 and a.shape[1] >= 2 and len(a):
                        return a[:, -2:] if a.shape[1] == 2 else a[:, 1:3] if a.shape[1] == 4 else a[:, :2]
    return None


def read_map_file(path: str | Path):
    """A map written by radarmap (map.yaml / .npz / .pgm) via radarmap.sinks.mapfiles."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: map file does not exist; expected a map.yaml (map_server) or .npz")
    from radarmap.sinks.mapfiles import read_map

    return read_map(p)


def trajectory_beside(path: Path) -> np.ndarray | None:
    rows = poses_beside(path)
    return None if rows is None else rows[:, 1:3]


def poses_beside(path: Path) -> np.ndarray | None:
    """(N, 4) t, x, y, θ of the trajectory.csv beside a map file (or in a map
    directory), if there is one."""
    path = Path(path)
    csv = (path if path.is_dir() else path.parent) / "trajectory.csv"
    if not csv.is_file():
        return None
    from radarmap.trajectory_csv import read_trajectory_csv

    return read_trajectory_csv(csv)


def load_truth(spec: str | Path, *, resolution_m: float | None = None, trajectory_only: bool = False) -> Truth:
    """Truth grid and trajectory from a scene, a log or a map_server map. A log with true
    poses but no laser scans gives grid None (trajectory metrics only); `trajectory_only`:
    do not read a log's laser scans at all."""
    from radarmap.errors import SceneError
    from radarmap.scenes import resolve_scene_path, scene_names

    p = Path(str(spec))
    if not p.exists():
        try:
            p = resolve_scene_path(spec)  # a built-in scene, e.g. indoor (the demo's) or entrance-hall
        except SceneError:
            raise InputError(f"--truth {spec}: does not exist; expected a scene YAML, a built-in scene "
                             f"({', '.join(scene_names())}), a CARMEN log or a map_server map.yaml") from None
    doc = _yaml_doc(p)
    if doc is not None and "walls" in doc:
        from radarmap.eval.scene_truth import scene_truth

        st = scene_truth(p, resolution_m=resolution_m or 0.1)
        return Truth(st.grid, st.trajectory[:, 1:3], "scene",
                     {"walls": st.walls, "behind_see_through": st.behind_see_through, "scene": st.scene,
                      "material_masks": st.material_masks}, poses=st.trajectory)
    if doc is not None and "image" in doc:
        m = read_map_file(p)
        return Truth(map_to_grid(m), map_trajectory_xy_m(m) if map_trajectory_xy_m(m) is not None
                     else trajectory_beside(p), "map", poses=poses_beside(p))
    if doc is not None:
        raise InputError(f"--truth {p}: YAML with neither 'walls' (scene) nor 'image' (map_server map)")
    from radarmap.eval.truth import lidar_truth_map
    from radarmap.measurement import LaserScan
    from radarmap.sources import open_source

    src = open_source(p)
    gt = src.ground_truth_poses()  # the truth of trajectory metrics: only what the format calls ground truth
    poses = None if gt is None or len(gt) == 0 else gt.as_array()
    if poses is not None and getattr(src, "kind", "") == "carmen":
        # A CARMEN log has no radar: what is scored against it was simulated along its corrected
        # poses (radarmap.pipeline.carmen_scene), whose clock starts at 0 at the first of them.
        poses[:, 0] -= poses[0, 0]
    if trajectory_only and poses is not None:
        return Truth(None, poses[:, 1:3], "log", poses=poses)
    tr = gt if poses is not None else (src.trajectory() if hasattr(src, "trajectory") else None)
    xy = None if tr is None or len(tr) == 0 else np.column_stack([tr.x_m, tr.y_m])
    scans = [m for m in src.measurements() if isinstance(m, LaserScan)]
    if not scans:
        if poses is None:
            raise InputError(f"--truth {p}: the log has neither laser scans nor ground-truth poses, expected a "
                             "log with a lidar (e.g. CARMEN) to score a map, or with ground-truth poses")
        return Truth(None, xy, "log", poses=poses)  # trajectory metrics only
    grid = lidar_truth_map(scans, resolution_m=resolution_m or 0.1)
    return Truth(grid, xy, "log", poses=poses)
