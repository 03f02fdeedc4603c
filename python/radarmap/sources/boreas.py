"""Boreas (Navtech CIR204-H) polar scans with Applanix ground truth, one Measurement per azimuth.

Layout (utiasASRL/pyboreas DATA_REFERENCE.md, "Data Organization"):
`<sequence>/radar/<timestamp>.png` and `<sequence>/applanix/radar_poses.csv`.
A file name is the scan's time at its middle azimuth: 16 digits are µs since
the epoch, other lengths 10^(len−10) units per second (pyboreas
`utils/utils.py get_time_from_filename`). Each PNG row is one azimuth in
Oxford's layout (pyboreas `utils/radar.py load_radar`): bytes 0–7 int64 time
of the azimuth (same units as the file name), 8–9 uint16 encoder
(azimuth = encoder·2π/5600), 10 unused (Boreas does not fill Oxford's valid
flag, so it is ignored), 11… power per range bin (value/255).

Ranges: bin i is at `i·bin_m + range_offset_m`. The bin is 0.0596 m for scans
before the radar upgrade at 1632182400 s and 0.04381 m after it (pyboreas
`utils/radar.py upgrade_time`); the offset −0.31 m is the one stated for Boreas
Navtech data in utiasASRL/steam_icp (`config/boreas_navtech_config.yaml
radar_range_offset`, applied as `rho = res·bin + range_offset` in
`radar/detector.inl`). The sources state no other offset for the upgraded
radar, so the same default applies to both; `bin_m=` / `range_offset_m=`
override. Bins at or below 0 m are left out of `range_m`/`profile`.

Poses: `applanix/radar_poses.csv`, header `GPSTime,easting,northing,altitude,
vel_east,vel_north,vel_up,roll,pitch,heading,angvel_z,angvel_y,angvel_x`: the
radar frame's pose in ENU at each scan's file time (DATA_REFERENCE.md "Pose
Files"). The rotation is pyboreas's `yawPitchRollToRot(heading, pitch, roll)`
= roll(r)·pitch(p)·yaw(y) with its frame-rotation matrices, taken as
C_enu_radar (`get_transform`). The radar frame's x axis gives the heading
θ = atan2(C[1,0], C[0,0]); its z axis gives the azimuth sense: the Boreas radar
frame has z down (roll ≈ π in the SDK's demo poses, and θ follows the velocity
direction there), so the encoder azimuth turns clockwise seen from above and
`pan_rad = −azimuth` (a z-up frame would give +azimuth). The robot is the
radar frame itself (mount at the origin, yaw 0). The world is ENU with the
first pose's easting/northing as origin (`metadata["world_origin"]`). Each
azimuth gets a pose interpolated in time between the per-scan rows.

Without `radar_poses.csv` the source refuses unless `poses="none"`.
Sniffing: a directory with `radar/*.png` and `applanix/` and no Oxford
`radar.timestamps`; otherwise open it with `kind="boreas-radar"`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.errors import LogError
from radarmap.sources.base import register_source
from radarmap.sources.navtech import NavtechPolarSource, no_poses_error
from radarmap.sources.oxford import load_polar_png

UPGRADE_TIME_S = 1632182400
BIN_M_BEFORE = 0.0596
BIN_M_AFTER = 0.04381
RANGE_OFFSET_M = -0.31
POSE_COLUMNS = ("GPSTime", "easting", "northing", "altitude", "vel_east", "vel_north", "vel_up",
                "roll", "pitch", "heading", "angvel_z", "angvel_y", "angvel_x")


def stamp_to_ns(stem: str, path: Path) -> int:
    """A Boreas file-name time stamp in ns (16 digits µs; else 10^(len−10) per second)."""
    if not stem.isdigit() or not 11 <= len(stem) <= 19:
        raise LogError(f"{path}: file name {stem!r} is not a time stamp; expected 16 digits "
                       f"(µs since 1970, e.g. 1606417230036848)")
    return int(stem) * 10 ** (19 - len(stem))


def rotation_enu_sensor(roll: float, pitch: float, heading: float) -> np.ndarray:
    """pyboreas `yawPitchRollToRot(y, p, r)` = roll(r) @ pitch(p) @ yaw(y)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(heading), math.sin(heading))
    r = np.array([[1, 0, 0], [0, cr, sr], [0, -sr, cr]])
    p = np.array([[cp, 0, -sp], [0, 1, 0], [sp, 0, cp]])
    y = np.array([[cy, sy, 0], [-sy, cy, 0], [0, 0, 1]])
    return r @ p @ y


def read_radar_poses(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t_ns, ENU x/y/θ (N,3), sense ±1 per row, raw easting/northing of row 0)."""
    try:
        f = open(path, newline="", encoding="ascii", errors="replace")
    except OSError as exc:
        raise LogError(f"{path}: cannot open Applanix poses ({exc})") from None
    with f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader, [])]
        if header[:len(POSE_COLUMNS)] != list(POSE_COLUMNS):
            raise LogError(f"{path}: line 1: header {header[:13]}; expected {list(POSE_COLUMNS)}")
        t, pose, sense = [], [], []
        for lineno, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) < len(POSE_COLUMNS):
                raise LogError(f"{path}: line {lineno}: {len(row)} fields, expected {len(POSE_COLUMNS)}")
            try:
                tn = stamp_to_ns(row[0].strip(), path)
                e, n, r, p, h = (float(row[i]) for i in (1, 2, 7, 8, 9))
            except ValueError:
                raise LogError(f"{path}: line {lineno}: non-numeric field in {row[:10]}; expected "
                               f"GPSTime, easting, northing, ..., roll, pitch, heading numbers") from None
            c = rotation_enu_sensor(r, p, h)
            t.append(tn)
            pose.append((e, n, math.atan2(c[1, 0], c[0, 0])))
            sense.append(1 if c[2, 2] >= 0 else -1)
    if not t:
        raise LogError(f"{path}: no pose rows")
    pose_a = np.array(pose)
    origin = pose_a[0, :2].copy()
    pose_a[:, :2] -= origin
    return np.array(t, dtype=np.int64), pose_a, np.array(sense), origin


@register_source
class BoreasRadarSource(NavtechPolarSource):
    """A Boreas sequence directory; see the module docstring."""

    kind = "boreas-radar"
    extensions = ("<dir with radar/*.png and applanix/radar_poses.csv>",)
    sensor = "Navtech CIR204-H"

    @classmethod
    def can_open(cls, path: Path) -> bool:
        return (path.is_dir() and (path / "radar").is_dir() and (path / "applanix").is_dir()
                and not (path / "radar.timestamps").exists()
                and any((path / "radar").glob("*.png")))

    def __init__(self, path: str | Path, *, bin_m: float | None = None,
                 range_offset_m: float = RANGE_OFFSET_M, mount_z_m: float = 0.0, **options: Any) -> None:
        super().__init__(path, **options)
        radar = self.path / "radar"
        if not radar.is_dir():
            raise LogError(f"{radar}: missing; expected a Boreas sequence with radar/<timestamp>.png")
        files = sorted(radar.glob("*.png"), key=lambda p: (len(p.stem), p.stem))
        if not files:
            raise LogError(f"{radar}: no <timestamp>.png scans")
        self.scan_paths = files
        self.scan_ns = np.array([stamp_to_ns(p.stem, p) for p in files], dtype=np.int64)
        order = np.argsort(self.scan_ns, kind="stable")
        self.scan_paths = [files[i] for i in order]
        self.scan_ns = self.scan_ns[order]
        self.n_scans = len(files)
        self.t0_ns = int(self.scan_ns[0])
        t_s = self.t0_ns * 1e-9
        self.bin_m = float(bin_m) if bin_m is not None else (BIN_M_AFTER if t_s > UPGRADE_TIME_S else BIN_M_BEFORE)
        self.range_offset_m = float(range_offset_m)
        n_bins = load_polar_png(self.scan_paths[0])[3].shape[1]
        r = np.arange(n_bins) * self.bin_m + self.range_offset_m
        self._first_bin = int(np.searchsorted(r, 0.0, side="right"))
        self.range_m = r[self._first_bin:].astype(np.float32)
        self.range_m.flags.writeable = False
        self._n_bins = n_bins
        self.mount = type(self.mount)(x_m=0.0, y_m=0.0, z_m=mount_z_m, yaw_rad=0.0)
        gt = self.path / "applanix" / "radar_poses.csv"
        origin = None
        self._sense_t = np.array([self.t0_ns], dtype=np.int64)
        self._sense = np.array([-1])
        if self.poses_mode == "truth":
            if not gt.is_file():
                raise no_poses_error(self.path, f"{gt} is missing")
            t, poses, sense, origin = read_radar_poses(gt)
            self.set_ground_truth(t, poses, gt)
            self._sense_t, self._sense = t, sense
        self.finish_metadata(
            bin_m=self.bin_m, range_offset_m=self.range_offset_m,
            range_axis="i·bin_m + range_offset_m (bins ≤ 0 m dropped)", first_bin=self._first_bin,
            world_origin=None if origin is None else {"easting_m": float(origin[0]), "northing_m": float(origin[1])},
            ground_truth_file=str(gt) if self.has_poses() else None,
        )

    def scan_time_ns(self, index: int) -> int:
        return int(self.scan_ns[index])

    def scan(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        path = self.scan_paths[index]
        stamps, az, _valid, power = load_polar_png(path)
        if power.shape[1] != self._n_bins:
            raise LogError(f"{path}: {power.shape[1]} range bins, expected {self._n_bins} like the first scan")
        t_file = int(self.scan_ns[index])
        scale = 10 ** (19 - len(path.stem))
        t_ns = stamps.astype(np.int64) * scale
        mid = int(t_ns[len(t_ns) // 2])
        if abs(mid - t_file) > 1_000_000_000:
            raise LogError(f"{path}: row {len(t_ns) // 2}: azimuth time {int(stamps[len(t_ns) // 2])} is "
                           f"{(mid - t_file) * 1e-9:.3g} s from the file name's {path.stem}; expected the "
                           f"same units and within 1 s (Boreas stamps a scan at its middle azimuth)")
        k = min(int(np.searchsorted(self._sense_t, t_file)), len(self._sense) - 1)
        return t_ns, az, power[:, self._first_bin:], int(self._sense[k])
