"""Writes docs/images/mapper-before-after.png: the built-in indoor scene mapped
by the thesis algorithm and by arc-carving (the default), beside its floor plan.

    .venv/bin/python scripts/mapper_before_after.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import yaml  # noqa: E402
from radarmap.mapping import Mapper  # noqa: E402
from radarmap.mapping.walls import extract_walls  # noqa: E402
from radarmap.plots.floorplan import draw_floor_plan  # noqa: E402
from radarmap.sim import Simulator, builtin_scene, builtin_scene_yaml  # noqa: E402
from radarmap.sinks.mappng import occupancy_rgb  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "images" / "mapper-before-after.png"


def main() -> None:
    maps = {}
    for algorithm in ("thesis", "arc-carving"):
        mapper = Mapper(0.05, algorithm)
        for rec in Simulator(builtin_scene("indoor"), seed=1).run():
            mapper.integrate(rec)
        maps[algorithm] = mapper.map()
    fig, axes = plt.subplots(1, 3, figsize=(18, 6.2), sharex=True, sharey=True)
    for ax, (algorithm, m) in zip(axes, maps.items()):
        x0, x1, y0, y1 = m.extent_m()
        ax.imshow(occupancy_rgb(m), origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
        if algorithm == "arc-carving":
            for w in extract_walls(m):
                ax.plot([w.start_xy_m[0], w.end_xy_m[0]], [w.start_xy_m[1], w.end_xy_m[1]], color=(0, 0.62, 0.58), lw=1.2)
        ax.set_title(f"{algorithm}{' (default, fitted walls in teal)' if algorithm == 'arc-carving' else ' (before)'}")
        ax.set_xlabel("x [m]")
    draw_floor_plan(axes[2], yaml.safe_load(builtin_scene_yaml("indoor")))
    axes[2].set_title("scene floor plan")
    axes[0].set_ylabel("y [m]")
    axes[0].set_xlim(-3, 15)
    axes[0].set_ylim(-3, 11)
    fig.suptitle("built-in indoor scene, 61 s, Table 4.1, 5 cm cells: free = orange, occupied = dark, unknown = grey")
    fig.tight_layout()
    fig.savefig(OUT, dpi=80)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
