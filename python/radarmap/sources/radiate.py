"""RADIATE (Navtech CTS350-X) polar scans with GPS/IMU poses and the Velodyne frames as laser scans.

Layout (marcelsheeny/radiate_sdk `README.md` "Folder Structure and File
Format", `config/config.yaml`, `radiate.py load_timestamp/read_lidar`):

- `Navtech_Polar.txt`: one `Frame: 000001 Time: 1574859771.744660272` line per
  scan (UNIX seconds); `Navtech_Polar/<frame:06d>.png`: 8-bit, rows are 576
  range bins of 0.173611 m (`radar_calib.range_res`; index 0 is 0 m) and columns
  400 azimuths (column j at j·2π/400). The image axis of length 400 is taken as
  the azimuth axis, so a 400 × 576 transposed image reads the same.
  Values are the sensor's dB-quantised power; `profile` is value/255.
- `GPS_IMU_Twist.txt` + `GPS_IMU_Twist/<frame:06d>.txt`: 18 lines, line 1
  latitude, longitude, altitude; line 5 the IMU orientation quaternion
  x, y, z, w; line 17 a velocity.
- `velo_lidar.txt` + `velo_lidar/<frame:06d>.csv`: `x, y, z, intensity, ring`
  per point in the lidar frame (x forward, y left, z up).

Poses ("truth" here means the GPS, as good as a consumer GPS/IMU): position
from latitude/longitude in a local east-north plane at the first fix
(equirectangular, WGS-84 equatorial radius; < 1 cm error over a few km).
Heading from the GPS velocity (line 17), which is north, east, down: in the
SDK's sample `fog_6_0`, frames 2→37, the track from the positions points
−143.7° (ENU, counter-clockwise from east) and atan2(v_north, v_east) −143.3°,
while the IMU quaternion's yaw reads +159° (ENU) / −69° (as NED) — 57°–75° off
the direction of travel — so the IMU orientation is not used. Below
`min_speed_mps` (0.5) the heading is held from the nearest faster sample;
a sequence that never moves has no heading and refuses (use `poses="none"`).
The radar is the SDK's reference frame (`radar_calib` T = R = 0): the robot is
the radar, mount at the origin. Navtech azimuths turn clockwise seen from
above (`pan_rad = −azimuth`, as Oxford's CTS350-X; `clockwise=False` flips).

Time: a scan's `Time` is taken as the start of its sweep and azimuth j is at
`Time + (j + 0.5)/400·period` with the median frame spacing as the period —
the dataset does not say which part of the sweep it stamps.

Lidar: every `velo_lidar` frame inside the radar scans' time span becomes a
`LaserScan` (angular bins of `lidar_bin_deg`, nearest point with
`lidar_z_band_m[0] ≤ z ≤ lidar_z_band_m[1]`, bins without a point at
`lidar_max_range_m` = no return), at the robot pose composed with the lidar's
place on the radar frame, `config/default-calib.yaml lidar_calib`
T = (0.6003, −0.120102) m and yaw R[2] = 0.000934 rad (taken as the lidar's
pose in the radar frame). `lidar=False` leaves them out.

Sniffing: a directory with `Navtech_Polar.txt` and `Navtech_Polar/`.
"""

from __future__ import annotations

import heapq
import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import LogError
from radarmap.measurement import LaserScan, Measurement, Pose2D
from radarmap.sources.base import register_source
from radarmap.sources.navtech import (
    NavtechPolarSource,
    no_poses_error,
    polar_axes,
    read_gray_png,
)

BIN_M = 0.173611
N_AZIMUTHS = 400
EARTH_RADIUS_M = 6378137.0
LIDAR_MOUNT = (0.6003, -0.120102, 0.000934)
GPS_LINES = 18


def read_frame_times(path: Path) -> tuple[list[int], np.ndarray]:
    """(frame ids, times in ns) of a RADIATE `<sensor>.txt`."""
    frames, times = [], []
    try:
        f = open(path, encoding="ascii", errors="replace")
    except OSError as exc:
        raise LogError(f"{path}: cannot open frame times ({exc})") from None
    with f:
        for lineno, line in enumerate(f, start=1):
            tok = line.split()
            if not tok:
                continue
            if len(tok) != 4 or tok[0] != "Frame:" or tok[2] != "Time:":
                raise LogError(f"{path}: line {lineno}: {line.strip()[:60]!r}; expected "
                               f"'Frame: <N> Time: <sec>.<nsec>'")
            sec, _, frac = tok[3].partition(".")
            try:
                frame = int(tok[1])
                t = int(sec) * 1_000_000_000 + (int((frac + "000000000")[:9]) if frac else 0)
            except ValueError:
                raise LogError(f"{path}: line {lineno}: frame {tok[1]!r} / time {tok[3]!r}; expected "
                               f"an integer frame and <sec>.<nsec>") from None
            frames.append(frame)
            times.append(t)
    if not frames:
        raise LogError(f"{path}: no 'Frame: <N> Time: <sec>.<nsec>' lines")
    return frames, np.array(times, dtype=np.int64)


def read_gps_file(path: Path) -> tuple[float, float, float, float]:
    """(latitude°, longitude°, v_north, v_east) of one GPS_IMU_Twist frame."""
    try:
        lines = [ln for ln in path.read_text(encoding="ascii", errors="replace").splitlines() if ln.strip()]
    except OSError as exc:
        raise LogError(f"{path}: cannot read GPS/IMU frame ({exc})") from None
    if len(lines) < GPS_LINES:
        raise LogError(f"{path}: {len(lines)} lines, expected {GPS_LINES} (lat/lon/alt, covariance, "
                       f"IMU, …, velocity on line 17)")
    out = []
    for lineno, want in ((1, 2), (17, 2)):
        fields = lines[lineno - 1].split(",")
        try:
            out.extend(float(x) for x in fields[:want])
        except ValueError:
            raise LogError(f"{path}: line {lineno}: {lines[lineno - 1].strip()[:60]!r}; expected "
                           f"comma-separated numbers") from None
        if len(fields) < 3:
            raise LogError(f"{path}: line {lineno}: {len(fields)} values, expected 3")
    return out[0], out[1], out[2], out[3]


def gps_poses(seq: Path, min_speed_mps: float) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """(t_ns, x/y/θ (N,3) in the local east-north plane, (lat0, lon0))."""
    frames, t = read_frame_times(seq / "GPS_IMU_Twist.txt")
    rows = []
    for fr in frames:
        p = seq / "GPS_IMU_Twist" / f"{fr:06d}.txt"
        if not p.is_file():
            raise LogError(f"{p}: listed in GPS_IMU_Twist.txt but missing")
        rows.append(read_gps_file(p))
    a = np.array(rows)
    lat0, lon0 = float(a[0, 0]), float(a[0, 1])
    x = np.radians(a[:, 1] - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    y = np.radians(a[:, 0] - lat0) * EARTH_RADIUS_M
    speed = np.hypot(a[:, 2], a[:, 3])
    moving = speed >= min_speed_mps
    if not moving.any():
        raise no_poses_error(seq, f"the GPS never moves faster than {min_speed_mps} m/s, so it gives no heading")
    heading = np.arctan2(a[:, 2], a[:, 3])  # v_north, v_east → counter-clockwise from east
    idx = np.nonzero(moving)[0]
    nearest = idx[np.clip(np.searchsorted(idx, np.arange(len(a))), 0, len(idx) - 1)]
    prev = idx[np.clip(np.searchsorted(idx, np.arange(len(a))) - 1, 0, len(idx) - 1)]
    pick = np.where(np.abs(t[prev] - t) < np.abs(t[nearest] - t), prev, nearest)
    heading = np.where(moving, heading, heading[pick])
    return t, np.column_stack([x, y, heading]), (lat0, lon0)


def lidar_to_scan(points: np.ndarray, bin_deg: float, z_band: tuple[float, float],
                  max_range_m: float) -> tuple[float, float, np.ndarray]:
    n = int(round(360.0 / bin_deg))
    inc = 2.0 * math.pi / n
    ranges = np.full(n, max_range_m, dtype=np.float32)
    if len(points):
        z = points[:, 2]
        keep = (z >= z_band[0]) & (z <= z_band[1])
        x, y = points[keep, 0], points[keep, 1]
        r = np.hypot(x, y)
        ok = (r > 0) & (r < max_range_m)
        b = np.floor((np.arctan2(y[ok], x[ok]) + math.pi) / inc).astype(np.int64) % n
        np.minimum.at(ranges, b, r[ok].astype(np.float32))
    return -math.pi + 0.5 * inc, inc, ranges


@register_source
class RadiateSource(NavtechPolarSource):
    """A RADIATE sequence directory; see the module docstring."""

    kind = "radiate"
    extensions = ("<dir with Navtech_Polar.txt and Navtech_Polar/*.png>",)
    sensor = "Navtech CTS350-X"

    @classmethod
    def can_open(cls, path: Path) -> bool:
        return path.is_dir() and (path / "Navtech_Polar.txt").is_file() and (path / "Navtech_Polar").is_dir()

    def __init__(self, path: str | Path, *, bin_m: float = BIN_M, n_azimuths: int = N_AZIMUTHS,
                 clockwise: bool = True, min_speed_mps: float = 0.5, lidar: bool = True,
                 lidar_bin_deg: float = 0.5, lidar_z_band_m: tuple[float, float] = (-1.0, 1.0),
                 lidar_max_range_m: float = 100.0, lidar_mount: tuple[float, float, float] = LIDAR_MOUNT,
                 **options: Any) -> None:
        super().__init__(path, **options)
        frames, t = read_frame_times(self.path / "Navtech_Polar.txt")
        self.scan_paths = [self.path / "Navtech_Polar" / f"{fr:06d}.png" for fr in frames]
        missing = [p for p in self.scan_paths if not p.is_file()]
        if missing:
            raise LogError(f"{missing[0]}: listed in Navtech_Polar.txt but missing ({len(missing)} scans missing)")
        order = np.argsort(t, kind="stable")
        self.scan_paths = [self.scan_paths[i] for i in order]
        self.scan_ns = t[order]
        self.n_scans = len(self.scan_paths)
        self.n_azimuths = int(n_azimuths)
        self.sense = -1 if clockwise else 1
        self.bin_m = float(bin_m)
        self.period_ns = int(np.median(np.diff(self.scan_ns))) if self.n_scans > 1 else 250_000_000
        first = polar_axes(read_gray_png(self.scan_paths[0], "RADIATE polar scan"), self.n_azimuths,
                           self.scan_paths[0], "576 range rows × 400 azimuth columns")
        self._n_bins = first.shape[1]
        self.range_m = (np.arange(self._n_bins) * self.bin_m).astype(np.float32)
        self.range_m.flags.writeable = False
        self.t0_ns = int(self.scan_ns[0])
        origin = None
        if self.poses_mode == "truth":
            if not (self.path / "GPS_IMU_Twist.txt").is_file():
                raise no_poses_error(self.path, f"{self.path / 'GPS_IMU_Twist.txt'} is missing")
            gt, poses, origin = gps_poses(self.path, min_speed_mps)
            self.set_ground_truth(gt, poses, self.path / "GPS_IMU_Twist.txt")
        self.lidar = lidar and (self.path / "velo_lidar.txt").is_file()
        self.lidar_bin_deg, self.lidar_z_band_m = float(lidar_bin_deg), tuple(lidar_z_band_m)
        self.lidar_max_range_m, self.lidar_mount = float(lidar_max_range_m), tuple(lidar_mount)
        self._lidar: list[tuple[int, Path]] = []
        if self.lidar:
            lf, lt = read_frame_times(self.path / "velo_lidar.txt")
            lo, hi = int(self.scan_ns[0]), int(self.scan_ns[-1]) + self.period_ns
            self._lidar = sorted((int(tt), self.path / "velo_lidar" / f"{fr:06d}.csv")
                                 for fr, tt in zip(lf, lt) if lo <= tt <= hi)
        self.finish_metadata(
            bin_m=self.bin_m, range_axis="i·bin_m (index 0 = 0 m)", scan_period_s=self.period_ns * 1e-9,
            azimuth_sense="clockwise" if clockwise else "counter-clockwise", stamp="start of sweep (assumed)",
            pose_source="GPS position + GPS velocity heading" if self.has_poses() else None,
            world_origin=None if origin is None else {"latitude_deg": origin[0], "longitude_deg": origin[1]},
            n_laser_scans=len(self._lidar),
        )

    def scan_time_ns(self, index: int) -> int:
        return int(self.scan_ns[index])

    def scan(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        path = self.scan_paths[index]
        img = polar_axes(read_gray_png(path, "RADIATE polar scan"), self.n_azimuths, path,
                         "576 range rows × 400 azimuth columns")
        if img.shape[1] != self._n_bins:
            raise LogError(f"{path}: {img.shape[1]} range bins, expected {self._n_bins} like the first scan")
        j = np.arange(self.n_azimuths)
        t_ns = int(self.scan_ns[index]) + ((j + 0.5) / self.n_azimuths * self.period_ns).astype(np.int64)
        return t_ns, j * (2.0 * math.pi / self.n_azimuths), img.astype(np.float32) / np.float32(255.0), self.sense

    def read_lidar(self, path: Path) -> np.ndarray:
        """(N, 5) x, y, z, intensity, ring of one velo_lidar frame."""
        if not path.is_file():
            raise LogError(f"{path}: listed in velo_lidar.txt but missing")
        rows = []
        with open(path, encoding="ascii", errors="replace") as f:
            for lineno, line in enumerate(f, start=1):
                fields = line.strip().split(",")
                if fields == [""]:
                    continue
                try:
                    vals = [float(x) for x in fields]
                except ValueError:
                    if lineno == 1:
                        continue  # a header line
                    raise LogError(f"{path}: line {lineno}: {line.strip()[:60]!r}; expected "
                                   f"x, y, z, intensity, ring numbers") from None
                if len(vals) != 5:
                    raise LogError(f"{path}: line {lineno}: {len(vals)} fields, expected 5 (x, y, z, intensity, ring)")
                rows.append(vals)
        return np.array(rows, dtype=np.float64).reshape(-1, 5)

    def laser_scans(self) -> Iterator[LaserScan]:
        mx, my, myaw = self.lidar_mount
        for t_ns, path in self._lidar:
            at = self.poses_at(np.array([t_ns], dtype=np.int64))  # None: too far outside the ground truth
            if at is None:
                continue
            p = at[0]
            c, s = math.cos(p[2]), math.sin(p[2])
            robot = Pose2D(float(p[0] + c * mx - s * my), float(p[1] + s * mx + c * my),
                           float(math.remainder(p[2] + myaw, 2 * math.pi)))
            a0, inc, ranges = lidar_to_scan(self.read_lidar(path), self.lidar_bin_deg,
                                            self.lidar_z_band_m, self.lidar_max_range_m)
            yield LaserScan(t_s=(t_ns - self.t0_ns) * 1e-9, robot=robot, angle_min_rad=a0,
                            angle_increment_rad=inc, ranges_m=ranges, max_range_m=self.lidar_max_range_m,
                            extra={"file": str(path), "frame": "lidar"})

    def measurements(self) -> Iterator[Measurement | LaserScan]:
        radar = super().measurements()
        if not self._lidar:
            yield from radar
            return
        yield from heapq.merge(radar, self.laser_scans(), key=lambda r: r.t_s)
