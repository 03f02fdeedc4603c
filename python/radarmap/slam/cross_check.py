"""How well a trajectory's passes through a building agree with each other.

The Lambda SLAM is chaotic: one loop closure more or less and the trajectory
after it goes another way, and the best of a few neighbouring settings is far
better than any one of them (docs/slam.md). A map built from a run explains
the measurements it was built from wherever their poses are, so no score of a
run's own map tells a good run from a broken one. What drift breaks is the
agreement *between passes*: a stretch of the drive placed wrongly sees its
walls where the other passes did not.

The check: the trajectory is cut into chunks of `chunk_s`; each chunk's
measurements are checked against the arc-carving map of every other chunk
but its two neighbours (other passes through the building, not the same
walls seen a moment earlier). A measurement agrees when its nearest echo lies
within `tol_m` of the first occupied cell of that map along its boresight;
it is counted only where that map lies on the ray at all (where the passes
overlap). `PassCheck` runs the front end once per drive; each trajectory
checked then costs one map per chunk.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from radarmap.eval.grid import Grid
from radarmap.mapping.carving import CarvingBackend
from radarmap.measurement import Measurement
from radarmap.slam.detections import front_end_batches
from radarmap.slam.poses import compose

OCCUPIED = 0.65       # a map cell at or above this occupancy blocks the ray
MIN_OTHER = 100       # measurements the other passes' map needs to be built at all
FIRST_STEP_M = 0.3    # the ray is read from this range out (the sensor's own cell is never a wall)
# The maps the check reads: arc-carving as the check's tolerance and the choice
# among runs were settled on (docs/slam.md), without the later sharing by
# mass, the wider sharing wedge (docs/mapper.md, "Sharing by mass"), the
# weak echoes drawn ("Speed now") and the later misses from other orientations
# ("Misses from other orientations, 0.08").
CHECK_MAP_PARAMS = {"share_mass_power": 0.0, "hit_wedge_beamwidths": 1.0, "weak_echo_draw": 0.0, "lam_other": 0.05}
MAP_RATE_HZ = 10.0    # the other passes' maps take at most this many measurements a second: a wall needs a
                      # few looks, not every one (the check costs chunks × map, so this keeps it in proportion)


@dataclass(frozen=True)
class Agreement:
    share: float      # share of the checked measurements that agree
    checked: int      # measurements checked: an echo, and the other passes' map on the ray
    chunks: int       # chunks the trajectory was cut into

    def as_dict(self) -> dict[str, float | int]:
        return {"agreement": round(self.share, 4), "checked": self.checked, "chunks": self.chunks}


def boresight_range_m(sensor_xy_m: np.ndarray, bearing_rad: np.ndarray, occupied: Grid,
                      max_range_m: float) -> np.ndarray:
    """Range (m) of the first cell of `occupied` (p > 0) along each boresight
    from sensor_xy_m (n, 2) at bearing_rad (n,) (inf: none within max_range_m)."""
    sensor = np.asarray(sensor_xy_m, dtype=np.float64).reshape(-1, 2)
    bearing = np.asarray(bearing_rad, dtype=np.float64)
    steps_m = np.arange(FIRST_STEP_M, max_range_m, occupied.resolution_m / 2)
    row, col, inside = occupied.cell_of(sensor[:, :1] + steps_m * np.cos(bearing)[:, None],
                                        sensor[:, 1:] + steps_m * np.sin(bearing)[:, None])
    rows, cols = occupied.shape
    hit = inside & (occupied.p[np.clip(row, 0, rows - 1), np.clip(col, 0, cols - 1)] > 0)
    return np.where(hit.any(axis=1), steps_m[np.argmax(hit, axis=1)], np.inf)


def share_within(errors_m: np.ndarray, tol_m: float) -> float:
    """The share of PassCheck.errors_m within tol_m (0 when nothing was checked)."""
    return float(np.mean(errors_m <= tol_m)) if errors_m.size else 0.0


def _select(targets: dict[str, Any], local: np.ndarray) -> dict[str, Any]:
    """The targets of measurements `local` (increasing indices within their batch)."""
    offsets = np.asarray(targets["offsets"], dtype=np.int64)
    counts = np.diff(offsets)
    rows = np.repeat(np.isin(np.arange(counts.size), local), counts)
    out = {k: (np.asarray(v)[rows] if np.ndim(v) == 1 and k != "offsets" else v) for k, v in targets.items()}
    out["offsets"] = np.concatenate([[0], np.cumsum(counts[local])])
    return out


class PassCheck:
    """The check of one drive's measurements, for any number of trajectories of it."""

    def __init__(self, ms: Sequence[Measurement], carving_params: dict[str, Any] | None = None,
                 resolution_m: float = 0.1, map_rate_hz: float = MAP_RATE_HZ) -> None:
        self.carving_params = {**CHECK_MAP_PARAMS, **(carving_params or {})}
        self.resolution_m = resolution_m
        self.t_s = np.array([m.t_s for m in ms], dtype=np.float64)
        # The sensor on the robot: its mount offset and boresight relative to the robot's heading.
        self.mount = np.array([(m.mount.x_m, m.mount.y_m, m.mount.yaw_rad + m.pan_rad) for m in ms],
                              dtype=np.float64).reshape(-1, 3)
        self.beamwidth_rad = np.array([m.beamwidth_rad for m in ms], dtype=np.float64)
        self.batches = list(front_end_batches(ms, CarvingBackend(0.05, self.carving_params)))
        self.nearest_m = np.full(len(ms), np.nan)  # each measurement's nearest echo, every echo counted
        for a, _, t in self.batches:
            offsets, rng = np.asarray(t["offsets"], dtype=np.int64), np.asarray(t["range_m"], dtype=np.float64)
            has = np.flatnonzero(np.diff(offsets) > 0)
            if has.size:
                self.nearest_m[a + has] = np.minimum.reduceat(rng, offsets[has])
        span_s = float(self.t_s[-1] - self.t_s[0]) if len(ms) > 1 else 0.0
        stride = max(1, int(len(ms) / (span_s * map_rate_hz))) if span_s > 0 else 1
        self.in_map = np.arange(len(ms)) % stride == 0

    def _sensor(self, poses: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World sensor positions (k, 2) and boresights (k,) of measurements idx on robot poses (n, 3)."""
        # The boresight unwrapped: the rays only take its cosine and sine.
        return compose(poses[idx], self.mount[idx])[:, :2], poses[idx, 2] + self.mount[idx, 2]

    def _occupied_map(self, poses: np.ndarray, idx: np.ndarray) -> Grid:
        """The occupied cells (p 1) of the arc-carving map of measurements idx (increasing) on `poses`."""
        backend = CarvingBackend(self.resolution_m, self.carving_params)
        for a, b, targets in self.batches:
            part = idx[(idx >= a) & (idx < b)]
            if part.size:
                xy, bearing = self._sensor(poses, part)
                backend.integrate_targets(xy, bearing, self.beamwidth_rad[part], _select(targets, part - a))
        layers = backend.export()
        occupied = (layers["occupancy"] >= OCCUPIED) & layers["known"]
        origin = (float(layers["origin_xy_m"][0]), float(layers["origin_xy_m"][1]))
        return Grid(occupied.astype(float), layers["known"], origin, self.resolution_m)

    def errors_m(self, poses: np.ndarray, chunk_s: float, max_range_m: float = 10.0) -> tuple[np.ndarray, int]:
        """For each measurement checked (module docstring), |its nearest echo −
        the range at which its boresight meets the other passes' map| (m), and
        the number of chunks. `poses` (n, 3): x_m, y_m, θ_rad per measurement."""
        poses = np.asarray(poses, dtype=np.float64)
        n = len(self.t_s)
        chunk = ((self.t_s - self.t_s[0]) // chunk_s).astype(np.int64) if n else np.zeros(0, dtype=np.int64)
        echo = np.isfinite(self.nearest_m) & (self.nearest_m <= max_range_m)
        errors_m: list[np.ndarray] = []
        for k in np.unique(chunk):
            other = np.flatnonzero((np.abs(chunk - k) > 1) & self.in_map)
            mine = np.flatnonzero((chunk == k) & echo)
            if len(other) < MIN_OTHER or not len(mine):
                continue
            occupied = self._occupied_map(poses, other)
            seen_m = boresight_range_m(*self._sensor(poses, mine), occupied, max_range_m)
            met = np.isfinite(seen_m)  # only where the other passes' map lies on the ray: their overlap
            errors_m.append(np.abs(seen_m[met] - self.nearest_m[mine][met]))
        return (np.concatenate(errors_m) if errors_m else np.zeros(0)), int(chunk.max()) + 1 if n else 0

    def agreement(self, poses: np.ndarray, chunk_s: float, tol_m: float, max_range_m: float = 10.0) -> Agreement:
        """The share of errors_m within `tol_m`: how well the trajectory's passes agree."""
        errors_m, chunks = self.errors_m(poses, chunk_s, max_range_m)
        return Agreement(share_within(errors_m, tol_m), int(errors_m.size), chunks)
