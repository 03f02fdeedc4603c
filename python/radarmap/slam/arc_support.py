"""Arc intersection within a submap: where on its arc a detection's reflector lies.

A detection says "a reflector at range r somewhere across the 26° beam"; its
arc spans 2 m at 4.6 m. Within one submap (a sweep, a stretch of driving) the
same wall is seen from several poses and bearings, and their arcs cross where
the reflector is (arc intersection, as in Wijk & Christensen's triangulation
of sonar arcs). Each arc point's support is the number of *other*
measurements of the submap whose arcs pass within a cell of it; an arc keeps
the points whose support is at least `keep` × its best point's, and its other
slots take those points' places (an arc stays `arc` points, as the matcher
reads it). An arc that no other measurement supports is left as it was.
"""

from __future__ import annotations

import numpy as np


def support(pts_m: np.ndarray, owner: np.ndarray, cell_m: float) -> np.ndarray:
    """Per point (n, 2), how many other measurements (`owner`: (n,) measurement
    index) have a point in its cell or the eight around it."""
    if len(pts_m) == 0:
        return np.zeros(0)
    ij = np.floor(pts_m / cell_m).astype(np.int64)
    ij -= ij.min(axis=0) - 1
    width = int(ij[:, 1].max()) + 2
    own_cell = ij[:, 0] * width + ij[:, 1]
    # Each measurement marks its cells and their neighbours once.
    marks = np.unique(np.concatenate([np.stack([owner, own_cell + dx * width + dy], axis=1)
                                      for dx in (-1, 0, 1) for dy in (-1, 0, 1)]), axis=0)
    cells, count = np.unique(marks[:, 1], return_counts=True)
    return count[np.searchsorted(cells, own_cell)] - 1.0


def sharpen_arcs(pts_m: np.ndarray, weight: np.ndarray, owner: np.ndarray, arc: int, cell_m: float,
                 keep: float) -> tuple[np.ndarray, np.ndarray]:
    """The arcs' points (n, 2, `arc` per detection) and point weights (n,),
    each arc narrowed to its supported points (module docstring)."""
    if len(pts_m) == 0 or arc < 2:
        return pts_m, weight
    sup = support(pts_m, owner, cell_m).reshape(-1, arc)
    best = sup.max(axis=1, keepdims=True)
    good = (sup >= keep * best) | (best == 0)
    slots = np.arange(arc)
    out = pts_m.reshape(-1, arc, 2).copy()
    for r in np.flatnonzero(~good.all(axis=1)):
        g = np.flatnonzero(good[r])
        out[r] = out[r][g[slots % len(g)]]
    w = np.where(good, weight.reshape(-1, arc), 0.0)
    return out.reshape(-1, 2), w.reshape(-1)
