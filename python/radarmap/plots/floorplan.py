"""Draw a scene's floor plan (walls by material, targets, trajectory)."""

from __future__ import annotations

from typing import Any

import numpy as np

# Colours per built-in material; anything else is drawn grey.
MATERIAL_COLOURS = {
    "brick": "#8b3a1a",
    "concrete": "#555555",
    "ytong": "#b0a080",
    "glass": "#3fa7d6",
    "metal": "#222222",
    "aluminium": "#7a7a8a",
    "spruce": "#a0702a",
    "cardboard": "#c8a060",
    "cloth": "#b070b0",
    "paper": "#dddddd",
    "polystyrene": "#eeeeee",
}


def draw_floor_plan(ax, scene: dict[str, Any], *, trajectory_xy_m: np.ndarray | None = None) -> None:
    """Draw the walls, targets and (optionally) a trajectory of a scene dict
    (SPEC §4 layout) onto a matplotlib axis, in world metres."""
    seen: set[str] = set()
    for wall in scene.get("walls", []):
        pts = np.asarray(wall["points"], dtype=float)
        if wall.get("closed", False):
            pts = np.vstack([pts, pts[:1]])
        material = str(wall.get("material", "brick"))
        thickness_m = float(wall.get("thickness", 0.1))
        label = material if material not in seen else None
        seen.add(material)
        ax.plot(
            pts[:, 0], pts[:, 1],
            color=MATERIAL_COLOURS.get(material, "#888888"),
            linewidth=max(1.0, 12.0 * thickness_m), solid_capstyle="butt", label=label,
        )
    for target in scene.get("targets", []):
        x, y = target["position"][:2]
        marker = "^" if target.get("kind") == "corner_reflector" else "o"
        ax.plot([x], [y], marker=marker, color="#d62728", markersize=6, linestyle="none")
    if trajectory_xy_m is not None and len(trajectory_xy_m):
        ax.plot(trajectory_xy_m[:, 0], trajectory_xy_m[:, 1], color="#1f77b4", linewidth=1.0,
                linestyle="--", label="trajectory")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if seen:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
