"""A minimal occupancy grid record for evaluation (conventions: docs/conventions.md).

Arrays are [row, col] with row 0 at the bottom; `origin_xy_m` is the world
position of the lower-left corner of cell (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from radarmap.errors import InputError


@dataclass
class Grid:
    p: np.ndarray            # p(O) in [0, 1], 0.5 = no information
    known: np.ndarray        # bool, cells ever updated
    origin_xy_m: tuple[float, float]
    resolution_m: float

    def __post_init__(self) -> None:
        self.p = np.asarray(self.p, dtype=np.float64)
        if self.p.ndim != 2:
            raise InputError(f"grid p: shape {self.p.shape}, expected 2-D [row, col]")
        self.known = np.asarray(self.known, dtype=bool)
        if self.known.shape != self.p.shape:
            raise InputError(f"grid known: shape {self.known.shape}, expected {self.p.shape} like p")
        if not self.resolution_m > 0:
            raise InputError(f"grid resolution_m: {self.resolution_m}, expected > 0")
        self.origin_xy_m = (float(self.origin_xy_m[0]), float(self.origin_xy_m[1]))
        self.resolution_m = float(self.resolution_m)

    @property
    def shape(self) -> tuple[int, int]:
        return self.p.shape

    def cell_centres_xy_m(self) -> tuple[np.ndarray, np.ndarray]:
        """World x of every column centre and y of every row centre."""
        rows, cols = self.shape
        x = self.origin_xy_m[0] + (np.arange(cols) + 0.5) * self.resolution_m
        y = self.origin_xy_m[1] + (np.arange(rows) + 0.5) * self.resolution_m
        return x, y

    def cell_of(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(row, col, inside) of world points."""
        col = np.floor((np.asarray(x_m) - self.origin_xy_m[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((np.asarray(y_m) - self.origin_xy_m[1]) / self.resolution_m).astype(np.int64)
        inside = (row >= 0) & (row < self.shape[0]) & (col >= 0) & (col < self.shape[1])
        return row, col, inside


def as_grid(obj: Any, origin_xy_m=None, resolution_m=None, known=None) -> Grid:
    """Accept a Grid, a MapData, anything with p/known/origin_xy_m/resolution_m
    attributes or keys, or a bare p array (then origin and resolution are required)."""
    if isinstance(obj, Grid):
        return obj
    if isinstance(obj, dict):
        get = obj.get
    elif hasattr(obj, "occupancy") and hasattr(obj, "known") and hasattr(obj, "origin_xy_m"):
        # radarmap.mapping.MapData (a map read back from map.npz / map.yaml).
        p = np.asarray(obj.occupancy, dtype=np.float64)
        return Grid(p, np.asarray(obj.known, dtype=bool), tuple(obj.origin_xy_m), float(obj.resolution_m))
    elif hasattr(obj, "p") and hasattr(obj, "resolution_m"):
        def get(k, d=None):
            return getattr(obj, k, d)
    else:
        if origin_xy_m is None or resolution_m is None:
            raise InputError("grid: a bare array needs origin_xy_m and resolution_m")
        p = np.asarray(obj, dtype=np.float64)
        return Grid(p, (p != 0.5) if known is None else known, origin_xy_m, resolution_m)
    p = np.asarray(get("p"), dtype=np.float64)
    k = get("known")
    return Grid(p, (p != 0.5) if k is None else k, get("origin_xy_m"), get("resolution_m"))


def resample_to(src: Grid, dst: Grid) -> Grid:
    """`src` looked up at the centre of every `dst` cell (nearest cell); cells
    outside `src` are unknown (p 0.5)."""
    if (src.shape == dst.shape and src.resolution_m == dst.resolution_m
            and np.allclose(src.origin_xy_m, dst.origin_xy_m)):
        return src
    x, y = dst.cell_centres_xy_m()
    return _looked_up(src, dst, *src.cell_of(*np.meshgrid(x, y)))


def _looked_up(src: Grid, dst: Grid, row: np.ndarray, col: np.ndarray, inside: np.ndarray) -> Grid:
    """A grid on `dst`'s cells holding `src`'s cell (row, col) for each, unknown where not `inside`."""
    rr, cc = np.clip(row, 0, src.shape[0] - 1), np.clip(col, 0, src.shape[1] - 1)
    p = np.where(inside, src.p[rr, cc], 0.5)
    return Grid(p, inside & src.known[rr, cc], dst.origin_xy_m, dst.resolution_m)


def moved_onto(src: Grid, dst: Grid, yaw_rad: float, t_xy_m: Any) -> Grid:
    """`src` moved rigidly, a point x going to R(yaw)·x + t, and looked up at the
    centre of every `dst` cell (nearest cell); cells outside `src` are unknown.
    Scores a map built on an estimated trajectory in the truth's frame, moved by
    the same rigid alignment as the trajectory's ATE (radarmap.eval.trajectory)."""
    x, y = dst.cell_centres_xy_m()
    X, Y = np.meshgrid(x - float(t_xy_m[0]), y - float(t_xy_m[1]))
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    # The inverse motion: where in `src` each destination centre came from.
    return _looked_up(src, dst, *src.cell_of(c * X + s * Y, -s * X + c * Y))
