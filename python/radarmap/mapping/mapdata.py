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
