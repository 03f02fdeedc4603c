"""A map picture for people, in the thesis's style: free space warm orange,
occupied dark, unknown grey; optional trajectory, beam and laser overlays and
fitted wall segments; axes in metres."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import LinearSegmentedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Wedge

from radarmap.atomic import atomic_path
from radarmap.mapping.mapdata import MapData

if TYPE_CHECKING:
    from radarmap.mapping.walls import WallSegment

UNKNOWN_RGB = (0.62, 0.62, 0.62)
# p(O) 0 → warm orange, 0.5 → muted brown, 1 → near black.
OCCUPANCY_CMAP = LinearSegmentedColormap.from_list(
    "radarmap_thesis", [(0.0, (1.0, 0.62, 0.18)), (0.5, (0.72, 0.42, 0.22)), (1.0, (0.08, 0.04, 0.04))]
)
WALLS_RGB = (0.0, 0.62, 0.58)  # strong teal: apart from the orange/grey map, the cyan laser and the blue path
WALL_TICK_MAX_M = 0.25  # the free-side tick at a wall's middle is at most this long


def occupancy_rgb(m: MapData) -> np.ndarray:
    """(rows, cols, 3) float image, row 0 at the bottom."""
    occ = np.clip(np.nan_to_num(m.occupancy.astype(np.float64), nan=0.5), 0, 1)
    rgb = OCCUPANCY_CMAP(occ)[..., :3]
    rgb[~m.known.astype(bool)] = UNKNOWN_RGB
    return rgb


def _draw_walls(ax, walls: Sequence[WallSegment]) -> None:
    """Fitted wall segments as thin lines, each with a short tick towards its free side."""
    seg = np.array([[w.start_xy_m, w.end_xy_m] for w in walls], dtype=np.float64)
    ax.add_collection(LineCollection(seg, colors=[WALLS_RGB], linewidths=1.3, label="walls (fitted)", zorder=4))
    mid = seg.mean(axis=1)
    tick_m = np.minimum(0.15 * np.array([w.length_m for w in walls]), WALL_TICK_MAX_M)[:, None]
    ticks = np.stack([mid, mid + tick_m * np.array([w.normal_xy for w in walls])], axis=1)
    ax.add_collection(LineCollection(ticks, colors=[WALLS_RGB], linewidths=0.8, zorder=4))


def write_png(
    path: str | Path,
    m: MapData,
    title: str | None = None,
    max_beams: int = 40,
    walls: Sequence[WallSegment] | None = None,
) -> Path:
    """The map picture; `walls` (from radarmap.mapping.walls.extract_walls) are drawn on top."""
    h, w = m.shape
    x0, x1, y0, y1 = m.extent_m()
    v0, v1, u0, u1 = m.view_extent_m()
    aspect = (u1 - u0) / max(v1 - v0, 1e-9) if w and h else 1.0
    width_in = 8.0
    fig = Figure(figsize=(width_in, min(max(width_in * aspect, 3.0), 16.0) + 0.8), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.set_facecolor(UNKNOWN_RGB)
    if w and h:
        ax.imshow(occupancy_rgb(m), origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    ov = m.overlays
    beams = ov.get("beams")
    if beams is not None and len(beams):
        step = max(1, len(beams) // max_beams)
        for x, y, bearing, width, rng in list(beams)[::step]:
            ax.add_patch(
                Wedge((x, y), rng, np.degrees(bearing - width / 2), np.degrees(bearing + width / 2),
                      facecolor="none", edgecolor=(0.2, 0.5, 1.0, 0.35), linewidth=0.6)
            )
    laser = ov.get("laser_xy_m")
    if laser is not None and len(laser):
        pts = np.asarray(laser)
        ax.plot(pts[:, 0], pts[:, 1], ",", color=(0.0, 0.75, 0.9), alpha=0.6, label="laser")
    traj = ov.get("trajectory_xy_m")
    if traj is not None and len(traj):
        t = np.asarray(traj)
        ax.plot(t[:, 0], t[:, 1], "-", color=(0.1, 0.3, 0.9), linewidth=1.0, label="trajectory")
    if walls:
        _draw_walls(ax, walls)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    if w and h:
        ax.set_xlim(v0, v1)
        ax.set_ylim(u0, u1)
    ax.set_title(title or f"{m.algorithm or 'map'} — {m.resolution_m * 100:g} cm cells")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return Path(path)
