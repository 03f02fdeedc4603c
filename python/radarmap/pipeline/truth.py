"""The ground truth of a recorded building, the pipeline behind `radarmap truth LOG -o DIR`.

Writes into DIR: the lidar occupancy map of the log as a map_server pair
(map.yaml + map.pgm, radarmap.sinks.mapfiles.write_map_server), truth.png for
people, and the radar scene derived from it (scene.yaml + trajectory.csv,
radarmap.eval.truth.truth_scene) which the simulator loads. Every file is
written in a staging folder and moved in when all are complete
(radarmap.atomic.staged_dir).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.atomic import atomic_path, staged_dir, write_text
from radarmap.errors import InputError


def plot_truth_png(grid, trajectory_xy_m, path: Path, title: str) -> None:
    """The truth grid (white free, black occupied, grey unknown) with the trajectory."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    img = np.where(grid.known, 1.0 - grid.p, 0.75)
    x0, y0 = grid.origin_xy_m
    ext = [x0, x0 + grid.shape[1] * grid.resolution_m, y0, y0 + grid.shape[0] * grid.resolution_m]
    fig, ax = plt.subplots(figsize=(8, 8 * grid.shape[0] / max(grid.shape[1], 1) + 0.8))
    ax.imshow(img, origin="lower", extent=ext, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    if trajectory_xy_m is not None and len(trajectory_xy_m):
        ax.plot(trajectory_xy_m[:, 0], trajectory_xy_m[:, 1], color="#1f77b4", lw=0.8, label="trajectory")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(handles=[Patch(color="black", label="occupied"), Patch(facecolor="white", edgecolor="k", label="free"),
                       Patch(color="#bfbfbf", label="unknown")]
              + ([ax.lines[0]] if ax.lines else []), loc="upper right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def _scene_file(scene: dict, log: Path, n_scans: int) -> dict:
    """truth_scene's dict as a scene file: the format has no `source` field, so
    the source is named in the description."""
    s = scene.get("source", {})
    plain = {k: v for k, v in scene.items() if k not in ("source", "raster")}
    plain = {"version": 1, **plain}
    plain["description"] = (f"walls from the lidar map of {Path(str(s.get('log', log))).name} "
                            f"({s.get('n_scans', n_scans)} scans, {s.get('kind', 'carmen')})"
                            + (f"; time base {s['timebase']}" if s.get("timebase") else ""))
    return plain


def make_truth(log: Path, out_dir: Path, *, resolution_m: float = 0.1, material: str = "brick") -> dict:
    """Writes the truth files of `log` into `out_dir`; returns a summary dict."""
    import yaml

    from radarmap.errors import SceneError
    from radarmap.sim import load_scene

    try:  # the simulator's own material table decides, before anything is written
        load_scene({"walls": [{"material": material, "points": [[0, 0], [1, 0]]}]})
    except SceneError as exc:
        raise InputError(str(exc).replace("walls[0].material", "--material", 1)) from None

    from radarmap.eval.truth import lidar_truth_map, truth_scene
    from radarmap.measurement import LaserScan
    from radarmap.pipeline.carmen_scene import log_trajectory
    from radarmap.sinks.mapfiles import write_map_server
    from radarmap.sources import open_source
    from radarmap.trajectory_csv import write_trajectory_csv

    if not resolution_m > 0:
        raise InputError(f"--resolution: {resolution_m}, expected a positive cell size in m")
    src = open_source(log)
    scans = [m for m in src.measurements() if isinstance(m, LaserScan)]
    if not scans:
        raise InputError(f"{log}: no laser scans, expected a log with a lidar (e.g. CARMEN FLASER lines)")
    grid = lidar_truth_map(scans, resolution_m=resolution_m)
    tr = src.ground_truth_poses() or src.trajectory()
    traj_xy = np.column_stack([tr.x_m, tr.y_m])
    with staged_dir(out_dir) as tmp:
        write_map_server(tmp, grid.p, grid.origin_xy_m, grid.resolution_m, grid.known)
        plot_truth_png(grid, traj_xy, tmp / "truth.png", f"lidar truth of {log.name} ({resolution_m} m cells)")
        scene = truth_scene(log, material=material, resolution_m=resolution_m, out_dir=tmp, grid=grid)
        # the simulator's clock starts at 0: the log's poses shifted, repeated stamps dropped
        write_trajectory_csv(log_trajectory(log), tmp / "trajectory.csv")
        write_text(tmp / "scene.yaml", yaml.safe_dump(_scene_file(scene, log, len(scans)), sort_keys=False))
        written = sorted(p.name for p in tmp.iterdir())
    occ = int((grid.known & (grid.p >= 0.65)).sum())
    free = int((grid.known & (grid.p <= 0.196)).sum())
    return {"files": written, "occupied": occ, "free": free, "walls": len(scene["walls"]),
            "shape": grid.shape, "origin_xy_m": grid.origin_xy_m}
