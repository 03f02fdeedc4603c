"""What the Navtech polar-scan readers (Boreas, MulRan, RADIATE) share.

A subclass reads its layout and fills in, per scan, the azimuth times (int64
ns), the azimuths in the sensor's own sense, the power per range bin in
[0, 1] and the rotation sense (+1 counter-clockwise seen from above, −1
clockwise); this base turns them into one `Measurement` per azimuth in time
order with a pose interpolated from the dataset's ground truth.

Poses: `poses="truth"` (default) uses the dataset's ground truth and refuses
with a `LogError` when the sequence has none; `poses="none"` maps every scan in
the sensor frame (robot at the origin, `metadata["poses"] == "none"`,
`ground_truth_poses()` None). Azimuths farther than `max_extrapolation_s`
outside the ground-truth time range are never placed at an extrapolated
pose: their scans are dropped with one `InputWarning` and counted in
`metadata["scans_without_pose"]`.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import InputError, InputWarning, LogError
from radarmap.measurement import Measurement, Pose2D, SensorMount
from radarmap.pose_interp import interpolate_poses
from radarmap.sources.base import Source, Trajectory

# How a mapper reads a Navtech profile (arc-carving's noise model): the 8-bit
# power is in 0.5 dB steps, so one unit of value/255 is 127.5 dB of log power.
# Declared in every Navtech source's metadata (`profile_model`); `radarmap map`
# uses it unless the user's config sets these parameters.
NAVTECH_PROFILE_MODEL = {"profile_noise": "log-power", "profile_db_per_unit": 127.5}

POSE_MODES = ("truth", "none")


def check_poses_option(poses: str, kind: str) -> str:
    if poses not in POSE_MODES:
        raise InputError(f"poses: {poses!r} is invalid for a {kind} source "
                         f"(expected one of {', '.join(POSE_MODES)})")
    return poses


def no_poses_error(path: Path, what: str) -> LogError:
    return LogError(f"{path}: no usable poses for the radar scans ({what}); pass poses='none' "
                    f"(CLI: --poses none) to map each scan in the sensor frame")


def sorted_unique_times(t_ns: np.ndarray, poses: np.ndarray, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Ground truth sorted by time; repeated stamps keep their first row."""
    order = np.argsort(t_ns, kind="stable")
    t_ns, poses = t_ns[order], poses[order]
    keep = np.concatenate([[True], np.diff(t_ns) > 0])
    if keep.sum() == 0:
        raise LogError(f"{path}: no ground-truth rows")
    return t_ns[keep], poses[keep]


class NavtechPolarSource(Source):
    """Base of the Navtech polar-scan readers; see the module docstring."""

    sensor = "Navtech"

    def __init__(self, path: str | Path, *, poses: str = "truth", beamwidth_rad: float = math.radians(1.8),
                 max_extrapolation_s: float = 0.5, **options: Any) -> None:
        super().__init__(path, **options)
        self.poses_mode = check_poses_option(poses, self.kind)
        self.beamwidth_rad = float(beamwidth_rad)
        self.max_extrapolation_ns = int(max_extrapolation_s * 1e9)
        self.mount = SensorMount(x_m=0.0, y_m=0.0, z_m=0.0, yaw_rad=0.0)
        self._pose_t_ns: np.ndarray | None = None  # set by subclasses with ground truth
        self._poses: np.ndarray | None = None
        self.t0_ns = 0

    # --- subclasses ---------------------------------------------------------------
    n_scans: int = 0
    range_m: np.ndarray

    def scan(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(t_ns per azimuth, azimuth_rad in the sensor's sense, power[az, bin], sense ±1)."""
        raise NotImplementedError

    def scan_time_ns(self, index: int) -> int:
        raise NotImplementedError

    # --- shared -------------------------------------------------------------------
    def set_ground_truth(self, pose_t_ns: np.ndarray, poses: np.ndarray, source: Path) -> None:
        """Poses (N,3) of the robot (the frame `self.mount` is given in), world frame."""
        pose_t_ns, poses = sorted_unique_times(np.asarray(pose_t_ns, dtype=np.int64), poses, source)
        self._pose_t_ns, self._poses = pose_t_ns, poses

    def has_poses(self) -> bool:
        return self.poses_mode == "truth" and self._pose_t_ns is not None

    def poses_at(self, t_ns: np.ndarray) -> np.ndarray | None:
        """Interpolated poses, or None where any time lies too far outside the ground truth."""
        if not self.has_poses():
            return np.zeros((len(t_ns), 3))
        lo = self._pose_t_ns[0] - self.max_extrapolation_ns
        hi = self._pose_t_ns[-1] + self.max_extrapolation_ns
        if np.any(t_ns < lo) or np.any(t_ns > hi):
            return None
        return interpolate_poses(t_ns, self._pose_t_ns, self._poses)

    def finish_metadata(self, **extra: Any) -> None:
        n_az = int(self.scan(0)[2].shape[0]) if self.n_scans else 0
        self.metadata.update(
            kind=self.kind, sensor=self.sensor, n_scans=self.n_scans,
            n_azimuths_per_scan=n_az, n_bins=int(len(self.range_m)),
            n_records=self.n_scans * n_az, beamwidth_rad=self.beamwidth_rad,
            t0_ns=self.t0_ns, poses=self.poses_mode if self._pose_t_ns is not None else "none",
            ground_truth=self.has_poses(),
            frame=("world (see world_origin)" if self.has_poses()
                   else "sensor (no poses: every scan at the origin)"),
            mount_xyz_yaw=[self.mount.x_m, self.mount.y_m, self.mount.z_m, self.mount.yaw_rad],
            profile_model=dict(NAVTECH_PROFILE_MODEL),
        )
        self.metadata.update(extra)

    def measurements(self) -> Iterator[Measurement]:
        seq = 0
        dropped: list[int] = []
        for i in range(self.n_scans):
            t_ns, az, power, sense = self.scan(i)
            poses = self.poses_at(t_ns)
            if poses is None:
                dropped.append(i)
                continue
            pan = np.angle(np.exp(1j * sense * az))
            for k in np.argsort(t_ns, kind="stable"):
                yield Measurement(
                    seq=seq, t_s=(int(t_ns[k]) - self.t0_ns) * 1e-9,
                    robot=Pose2D(float(poses[k, 0]), float(poses[k, 1]), float(poses[k, 2])),
                    mount=self.mount, pan_rad=float(pan[k]), beamwidth_rad=self.beamwidth_rad,
                    range_m=self.range_m, profile=power[k],
                )
                seq += 1
        self.metadata["scans_without_pose"] = len(dropped)
        if dropped:
            warnings.warn(InputWarning(
                f"{self.path}: {len(dropped)} of {self.n_scans} scans lie more than "
                f"{self.max_extrapolation_ns * 1e-9:g} s outside the ground-truth poses and were "
                f"skipped (first: scan {dropped[0]} at t={self.scan_time_ns(dropped[0])} ns)"),
                stacklevel=2)

    def ground_truth_poses(self) -> Trajectory | None:
        if not self.has_poses():
            return None
        t = (self._pose_t_ns - self.t0_ns) * 1e-9
        p = self._poses
        return Trajectory(t, p[:, 0].copy(), p[:, 1].copy(), p[:, 2].copy())


def read_gray_png(path: Path, what: str) -> np.ndarray:
    """8-bit image as a 2-D uint8 array, or one LogError naming the file."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            raw = np.asarray(im.convert("L") if im.mode != "L" else im)
    except (OSError, ValueError) as exc:
        raise LogError(f"{path}: cannot read {what} ({exc})") from None
    if raw.ndim != 2:
        raise LogError(f"{path}: image shape {raw.shape}, expected a 2-D 8-bit {what}")
    return np.ascontiguousarray(raw, dtype=np.uint8)


def polar_axes(raw: np.ndarray, n_azimuths: int, path: Path, layout_hint: str) -> np.ndarray:
    """A polar image as [azimuth, range bin]: the axis of length `n_azimuths` is the
    azimuth axis (unambiguous unless both axes have that length)."""
    h, w = raw.shape
    if w == n_azimuths and h != n_azimuths:
        return raw.T
    if h == n_azimuths and w != n_azimuths:
        return raw
    raise LogError(f"{path}: image shape {raw.shape}, expected {layout_hint} "
                   f"(one axis of {n_azimuths} azimuths; pass n_azimuths= if the scan has another count)")
