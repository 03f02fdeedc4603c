"""A finished map: dense layers in the world frame plus what made it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class MapData:
    """Layers are 2-D arrays indexed [row, col], row 0 at the bottom (smallest y);
    `origin_xy_m` is the world position of the lower-left corner of cell (0, 0).
    `layers` holds at least "occupancy" (float32, 0.5 = unknown) and "known" (bool).
    `overlays` (optional, for the PNG): "trajectory_xy_m" (n, 2), "beams"
    [(x, y, bearing_rad, beamwidth_rad, range_m)], "laser_xy_m" (k, 2)."""

    resolution_m: float
    origin_xy_m: tuple[float, float]
    layers: dict[str, np.ndarray]
    algorithm: str = ""
    params: dict = field(default_factory=dict)
    overlays: dict = field(default_factory=dict)

    @property
    def occupancy(self) -> np.ndarray:
        return self.layers["occupancy"]

    @property
    def known(self) -> np.ndarray:
        return self.layers["known"]

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupancy.shape

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, col) of the cell containing world (x, y); may lie outside."""
        col = int(np.floor((x_m - self.origin_xy_m[0]) / self.resolution_m))
        row = int(np.floor((y_m - self.origin_xy_m[1]) / self.resolution_m))
        return row, col

    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the array in the world."""
        h, w = self.shape
        x0, y0 = self.origin_xy_m
        return (x0, x0 + w * self.resolution_m, y0, y0 + h * self.resolution_m)

    def view_extent_m(self, margin_m: float = 1.0) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) worth drawing: the known cells and the
        trajectory, `margin_m` round them, within the array. The array spans
        every cell a beam touched, mostly with too little evidence to be known
        (a look without echoes claims free space out to its maximum range), so
        the picture would otherwise be mostly unknown grey."""
        full = self.extent_m()
        rows, cols = np.nonzero(np.asarray(self.known, dtype=bool))
        if rows.size == 0:
            return full
        res = self.resolution_m
        x0, y0 = self.origin_xy_m
        xs = [x0 + cols.min() * res, x0 + (cols.max() + 1) * res]
        ys = [y0 + rows.min() * res, y0 + (rows.max() + 1) * res]
        traj = self.overlays.get("trajectory_xy_m")
        if traj is not None and len(traj):
            t = np.asarray(traj, dtype=np.float64).reshape(-1, 2)
            xs += [float(t[:, 0].min()), float(t[:, 0].max())]
            ys += [float(t[:, 1].min()), float(t[:, 1].max())]
        return (max(full[0], min(xs) - margin_m), min(full[1], max(xs) + margin_m),
                max(full[2], min(ys) - margin_m), min(full[3], max(ys) + margin_m))
