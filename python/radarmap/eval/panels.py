"""Report pictures: a map next to its ground truth, in world metres."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from radarmap.atomic import atomic_path
from radarmap.eval.grid import Grid


def _extent(g: Grid) -> list[float]:
    x0, y0 = g.origin_xy_m
    return [x0, x0 + g.shape[1] * g.resolution_m, y0, y0 + g.shape[0] * g.resolution_m]


def _show(ax, g: Grid, cmap, title: str):
    img = np.ma.masked_where(~g.known, g.p)
    ax.set_facecolor("#c8d7e6")  # unknown: light blue-grey, distinct from p = 0.5 grey
    im = ax.imshow(img, origin="lower", extent=_extent(g), cmap=cmap, vmin=0.0, vmax=1.0,
                   interpolation="nearest")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_aspect("equal")
    return im


def draw_panel(path: Path, truth: Grid | None, maps: Sequence[tuple[str, Grid]], *, title: str,
               trajectory_xy_m: np.ndarray | None = None, window: Grid | None = None,
               truth_title: str = "ground truth", truth_walls: np.ndarray | None = None) -> Path:
    """One row: the truth (if any), then each map, sharing axes; colour bar p(O);
    a legend for unknown cells, the trajectory and the truth walls drawn over the maps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    panels = ([(truth_title, truth)] if truth is not None else []) + list(maps)
    frame = window or truth or maps[0][1]
    ext = _extent(frame)
    aspect = (ext[3] - ext[2]) / max(ext[1] - ext[0], 1e-6)
    w_each = 3.6
    fig, axes = plt.subplots(1, len(panels), figsize=(w_each * len(panels) + 1.2, w_each * aspect + 1.4),
                             squeeze=False, sharex=True, sharey=True)
    cmap = plt.get_cmap("gray_r")
    im = None
    for ax, (name, g) in zip(axes[0], panels):
        im = _show(ax, g, cmap, name)
        if truth_walls is not None and g is not truth and truth is not None:
            # truth walls as a thin red outline so misses and ghosts stand out
            tx = truth.origin_xy_m[0] + (np.arange(truth.shape[1]) + 0.5) * truth.resolution_m
            ty = truth.origin_xy_m[1] + (np.arange(truth.shape[0]) + 0.5) * truth.resolution_m
            ax.contour(tx, ty, truth_walls.astype(float), levels=[0.5], colors="#e03030", linewidths=0.4)
        if trajectory_xy_m is not None and len(trajectory_xy_m):
            ax.plot(trajectory_xy_m[:, 0], trajectory_xy_m[:, 1], color="#1f77b4", lw=0.7, ls="--")
        ax.set_xlim(ext[0], ext[1])
        ax.set_ylim(ext[2], ext[3])
    handles = [Patch(facecolor="#c8d7e6", edgecolor="k", label="unknown"),
               Patch(facecolor="black", label="occupied (p≈1)"),
               Patch(facecolor="white", edgecolor="k", label="free (p≈0)")]
    if trajectory_xy_m is not None:
        handles.append(Line2D([], [], color="#1f77b4", ls="--", label="trajectory"))
    if truth_walls is not None and truth is not None:
        handles.append(Line2D([], [], color="#e03030", lw=1, label="truth walls (on maps)"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 0.93, 0.95))
    cax = fig.add_axes((0.94, 0.2, 0.012, 0.6))
    cb = fig.colorbar(im, cax=cax)
    cb.set_label("p(occupied)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
