"""Where the robot has been is free: the cells within `radius_m` of the
sensor's path (the sensor rides inside the robot's footprint). A side-facing
radar never looks at the ground it drives over, so without this the path a
planner must follow back is unknown in the map."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

# Consecutive positions farther apart than this are not joined (a jump: a
# replay's seek, a new log).
MAX_STEP_M = 1.0


class SensorPath:
    """The sensor positions integrated so far, in arrival order."""

    def __init__(self) -> None:
        self._parts: list[np.ndarray] = []

    def add(self, xy_m: np.ndarray) -> None:
        xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        ok = np.all(np.isfinite(xy) & (np.abs(xy) <= 1e6), axis=1)
        if ok.any():
            self._parts.append(xy[ok])  # a new array: boolean indexing copies

    def copy(self) -> SensorPath:
        """A path with the same positions, extended independently from now on."""
        other = SensorPath()
        other._parts = list(self._parts)  # the parts are never written to
        return other

    def snapshot(self) -> np.ndarray:
        """(n, 2) positions so far (not to be written to). The parts are joined
        once here, so a live map's redraws do not join every measurement's row again."""
        if len(self._parts) > 1:
            self._parts = [np.concatenate(self._parts)]
        return self._parts[0] if self._parts else np.zeros((0, 2))


def traversed_mask(path_xy_m: np.ndarray, col_min: int, row_min: int, shape: tuple[int, int],
                   resolution_m: float, radius_m: float) -> np.ndarray:
    """(rows, cols) bool: cells (of the grid whose cell (0, 0) is world cell
    (col_min, row_min)) whose centre lies within `radius_m` of the path."""
    mask = np.zeros(shape, dtype=bool)
    if radius_m <= 0 or len(path_xy_m) == 0 or 0 in shape:
        return mask
    xy = np.asarray(path_xy_m, dtype=np.float64)
    # Densify the joined segments to half-cell steps.
    seg = np.diff(xy, axis=0)
    step = np.hypot(seg[:, 0], seg[:, 1])
    joined = step <= MAX_STEP_M
    n = np.where(joined, np.ceil(step / (0.5 * resolution_m)), 0).astype(np.int64)
    reps = np.repeat(np.arange(len(seg)), n)
    frac = (np.arange(len(reps)) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(np.maximum(n, 1), n)
    pts = np.concatenate([xy, xy[reps] + frac[:, None] * seg[reps]])
    col = np.floor(pts[:, 0] / resolution_m).astype(np.int64) - col_min
    row = np.floor(pts[:, 1] / resolution_m).astype(np.int64) - row_min
    inside = (col >= 0) & (col < shape[1]) & (row >= 0) & (row < shape[0])
    if not inside.any():
        return mask
    mask[row[inside], col[inside]] = True
    k = int(np.floor(radius_m / resolution_m))
    if k >= 1:
        yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
        disc = np.hypot(xx, yy) * resolution_m <= radius_m
        # Dilate only the path's bounding box (a live map redraws often).
        r0, r1 = max(0, row[inside].min() - k), min(shape[0], row[inside].max() + k + 1)
        c0, c1 = max(0, col[inside].min() - k), min(shape[1], col[inside].max() + k + 1)
        mask[r0:r1, c0:c1] = ndimage.binary_dilation(mask[r0:r1, c0:c1], structure=disc)
    return mask
