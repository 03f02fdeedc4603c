"""The demo pipeline behind `radarmap demo`: the whole chain on a built-in scene.

Simulates the built-in indoor scene into an MCAP log, maps the log with the
default arc-carving algorithm, and writes OUTDIR with the map files, a picture of the map
beside the scene's floor plan, and a short report (measurements, timings).
"""

from __future__ import annotations

import time
from pathlib import Path

DEFAULT_SCENE = "indoor"
DEFAULT_OUTDIR = Path("out/demo")


def write_comparison_png(path: Path, map_npz: Path, scene_dict: dict, title: str) -> Path:
    """Map (thesis colours, fitted walls in teal when the map has them) beside
    the scene's floor plan, same world axes."""
    import matplotlib.pyplot as plt

    from radarmap.atomic import atomic_path
    from radarmap.plots.floorplan import draw_floor_plan
    from radarmap.sinks.mapfiles import read_map
    from radarmap.sinks.mappng import occupancy_rgb

    m = read_map(map_npz)
    x0, x1, y0, y1 = m.extent_m()
    traj = m.overlays.get("trajectory_xy_m")
    fig, (ax_map, ax_plan) = plt.subplots(1, 2, figsize=(13, 6), sharex=True, sharey=True)
    ax_map.imshow(occupancy_rgb(m), origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    if traj is not None and len(traj):
        ax_map.plot(traj[:, 0], traj[:, 1], color="#1f77b4", linewidth=0.8, linestyle="--")
    walls_path = Path(map_npz).with_name("walls.geojson")
    if walls_path.is_file():  # the fitted floor plan of arc-carving maps
        from radarmap.mapping.walls import read_walls_geojson
        from radarmap.sinks.mappng import WALLS_RGB

        for w in read_walls_geojson(walls_path):
            ax_map.plot([w.start_xy_m[0], w.end_xy_m[0]], [w.start_xy_m[1], w.end_xy_m[1]], color=WALLS_RGB, lw=1.2)
    ax_map.set_title(f"radar map ({m.algorithm}): free = orange, occupied = dark, unknown = grey")
    ax_map.set_xlabel("x [m]")
    ax_map.set_ylabel("y [m]")
    draw_floor_plan(ax_plan, scene_dict, trajectory_xy_m=traj)
    # Both panels show what the map knows and the whole floor plan.
    v0, v1, u0, u1 = m.view_extent_m()
    (p0, q0), (p1, q1) = ax_plan.dataLim.get_points()
    xl, yl = (min(v0, p0 - 0.5), max(v1, p1 + 0.5)), (min(u0, q0 - 0.5), max(u1, q1 + 0.5))
    ax_map.set_xlim(*xl)
    ax_map.set_ylim(*yl)
    fig.set_size_inches(13, min(max(6.5 * (yl[1] - yl[0]) / max(xl[1] - xl[0], 1e-9), 3.0), 13.0) + 1.2)
    ax_plan.set_title("scene floor plan (ground truth)")
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def run_demo(outdir: Path, *, scene: str = DEFAULT_SCENE, duration_s: float | None = None,
             algorithm: str = "arc-carving", progress: bool = True) -> dict:
    """Simulate, map, picture, report. Returns the report's figures."""
    import yaml
    from rich.console import Console

    from radarmap.atomic import write_text
    from radarmap.eval import evaluate_map
    from radarmap.eval.scene_truth import scene_truth_grid
    from radarmap.pipeline.map import run_map
    from radarmap.pipeline.simulate import simulate
    from radarmap.sinks.mapfiles import read_map
    from radarmap.sources import open_source

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    log = outdir / "run.mcap"
    t0 = time.perf_counter()
    sim_line = simulate(scene, log, duration_s=duration_s)
    sim_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    source = open_source(log)
    summary = run_map(source, outdir, algorithm, 0.05, {}, input_name=str(log),
                      progress=progress, console=Console(stderr=True))
    map_s = time.perf_counter() - t1

    # The scene as simulated travels in the log itself.
    scene_dict = yaml.safe_load(source.run_info.scene_yaml)
    m = read_map(outdir / "map.npz")
    traj = m.overlays.get("trajectory_xy_m")
    truth = scene_truth_grid(scene_dict, resolution_m=0.05)
    scores = evaluate_map(m, truth, tol_m=0.3, trajectory_xy_m=traj, near_m=8.0)
    png = write_comparison_png(outdir / "map_vs_scene.png", outdir / "map.npz", scene_dict,
                               f"radarmap demo: scene '{scene}', {summary['integrated']} measurements")
    figures = {
        "scene": scene,
        "measurements": summary["integrated"],
        "skipped": summary["skipped"],
        "simulate_s": round(sim_s, 2),
        "map_s": round(map_s, 2),
        "map_measurements_per_s": round(summary["integrated"] / map_s, 1) if map_s > 0 else None,
        "cells_updated": summary["cells_updated"],
        "recall": round(scores.recall, 3),
        "precision": round(scores.precision, 3),
        "wall_holes": int(scores.holes),
        "chamfer_m": round(scores.chamfer_m, 3),
    }
    report = [
        f"# radarmap demo: {scene}",
        "",
        sim_line,
        "",
        f"Mapped with the `{algorithm}` algorithm at 5 cm cells.",
        "",
        "| figure | value |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in figures.items()],
        "",
        "Scores against the scene's walls (tolerance 0.3 m, cells within 8 m of the trajectory).",
        "",
        "![map beside the floor plan](map_vs_scene.png)",
        "",
        "Files: run.mcap (open it in Foxglove), map.yaml + map.pgm (ROS map_server), map.png, map.npz, config.yaml.",
    ]
    write_text(outdir / "report.md", "\n".join(report) + "\n")
    figures["outdir"] = str(outdir)
    figures["picture"] = str(png)
    return figures
