"""MulRan (Navtech CIR204-H) polar scans with the global ground-truth poses, one Measurement per azimuth.

Layout (RPM-Robotics-Lab/file_player_mulran `src/ROSThread.cpp`: it reads
`<sequence>/sensor_data/radar/polar/<stamp>.png` as 8-bit gray and
`<sequence>/global_pose.csv`): file names are ns since the epoch. The polar
image's rows are range bins (3360) and its columns azimuths (400)
(gisbi-kim/RaPlace `python/polar_to_cartesian.py`: "height=3360 (range),
width=400 (angle)"; HuanYin94/radar-to-lidar-place-recognition
`matlab/MulRan_data/radar_sconcontext/saveRadarSC.m` crops rows to a range);
there are no Oxford metadata columns, so column j is azimuth j·2π/400. The
image axis of length `n_azimuths` (400) is taken as the azimuth axis, which is
unambiguous for 3360 × 400 images.

Ranges: bin i at its centre `(i + 0.5)·0.0596` m — the CIR204-H's 3360 bins of
0.0596 m span 200.256 m (pyboreas DATA_REFERENCE.md, same radar model;
url-kaist/outlier-robust-radar-odometry `src/radar_utils.cpp` uses
`i·res + res/2` for MulRan's CIR204 scans).

Time: a MulRan radar stamp is the end of its scan (url-kaist/
outlier-robust-radar-odometry `src/mulran_generate_gt.cpp`: "Timestamps in
MulRan are measured at the end of the scans"). There are no per-azimuth
stamps, so azimuth j is given `t − period + (j + 0.5)/400·period` with the
CIR204-H's 4 Hz (`scan_period_s=0.25`) — an assumption, as is the sweep
direction (`clockwise=True`, the Navtech convention of Oxford and Boreas:
`pan_rad = −azimuth`); no MulRan document states either.

Poses: `global_pose.csv`, no header, one `stamp_ns, r00, r01, r02, tx, r10,
r11, r12, ty, r20, r21, r22, tz` line per pose — T_world_base row-major 3×4
(file_player_mulran `SaveRosbag`; gisbi-kim/mulran-evaluation
`gt_maker/makeGTLiDARCoord.m` takes x, y, z from columns 5, 9, 13). The base
frame is x forward, y left, z up; the radar sits on it at (1.50, −0.04, 1.97) m
with yaw 0.9° (mulran_generate_gt.cpp `BASE2RADAR`, same numbers in
radar-to-lidar-place-recognition `extrinsics.txt`), which is the `mount`. The
world keeps the file's axes with the first pose's position as origin
(`metadata["world_origin"]`); θ = atan2(r10, r00).

Without `global_pose.csv` the source refuses unless `poses="none"`.
Sniffing: a directory with `sensor_data/radar/polar/`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.errors import LogError
from radarmap.measurement import SensorMount
from radarmap.sources.base import register_source
from radarmap.sources.navtech import NavtechPolarSource, no_poses_error, polar_axes, read_gray_png

BIN_M = 0.0596
N_AZIMUTHS = 400
SCAN_PERIOD_S = 0.25
RADAR_MOUNT = SensorMount(x_m=1.50, y_m=-0.04, z_m=1.97, yaw_rad=math.radians(0.9))


def read_global_pose(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_ns, x/y/θ (N,3) with the first position subtracted, that origin (x, y, z))."""
    t, rows = [], []
    try:
        f = open(path, encoding="ascii", errors="replace")
    except OSError as exc:
        raise LogError(f"{path}: cannot open ground-truth poses ({exc})") from None
    with f:
        for lineno, line in enumerate(f, start=1):
            fields = [x.strip() for x in line.strip().split(",")]
            if fields == [""]:
                continue
            if len(fields) != 13:
                raise LogError(f"{path}: line {lineno}: {len(fields)} fields, expected 13 "
                               f"(stamp_ns and a row-major 3×4 pose)")
            try:
                stamp = int(fields[0])
                m = [float(x) for x in fields[1:]]
            except ValueError:
                raise LogError(f"{path}: line {lineno}: non-numeric field in {fields[:4]}…; expected "
                               f"an integer ns stamp and 12 numbers") from None
            t.append(stamp)
            rows.append((m[3], m[7], m[11], math.atan2(m[4], m[0])))
    if not t:
        raise LogError(f"{path}: no pose lines")
    a = np.array(rows)
    origin = a[0, :3].copy()
    return np.array(t, dtype=np.int64), np.column_stack([a[:, 0] - origin[0], a[:, 1] - origin[1], a[:, 3]]), origin


@register_source
class MulranRadarSource(NavtechPolarSource):
    """A MulRan sequence directory; see the module docstring."""

    kind = "mulran-radar"
    extensions = ("<dir with sensor_data/radar/polar/*.png and global_pose.csv>",)
    sensor = "Navtech CIR204-H"

    @classmethod
    def can_open(cls, path: Path) -> bool:
        return path.is_dir() and (path / "sensor_data" / "radar" / "polar").is_dir()

    def __init__(self, path: str | Path, *, bin_m: float = BIN_M, n_azimuths: int = N_AZIMUTHS,
                 scan_period_s: float = SCAN_PERIOD_S, clockwise: bool = True,
                 mount: SensorMount = RADAR_MOUNT, **options: Any) -> None:
        super().__init__(path, **options)
        polar = self.path / "sensor_data" / "radar" / "polar"
        if not polar.is_dir():
            raise LogError(f"{polar}: missing; expected a MulRan sequence with sensor_data/radar/polar/<ns>.png")
        files = [p for p in polar.glob("*.png")]
        bad = [p for p in files if not p.stem.isdigit()]
        if bad:
            raise LogError(f"{bad[0]}: file name {bad[0].stem!r} is not a ns time stamp")
        if not files:
            raise LogError(f"{polar}: no <stamp_ns>.png scans")
        files.sort(key=lambda p: int(p.stem))
        self.scan_paths = files
        self.scan_ns = np.array([int(p.stem) for p in files], dtype=np.int64)
        self.n_scans = len(files)
        self.n_azimuths = int(n_azimuths)
        self.bin_m = float(bin_m)
        self.scan_period_ns = int(scan_period_s * 1e9)
        self.sense = -1 if clockwise else 1
        self.mount = mount
        first = polar_axes(read_gray_png(files[0], "MulRan polar scan"), self.n_azimuths, files[0],
                           "3360 range rows × 400 azimuth columns")
        self._n_bins = first.shape[1]
        self.range_m = ((np.arange(self._n_bins) + 0.5) * self.bin_m).astype(np.float32)
        self.range_m.flags.writeable = False
        self.t0_ns = int(self.scan_ns[0]) - self.scan_period_ns
        gt = self.path / "global_pose.csv"
        origin = None
        if self.poses_mode == "truth":
            if not gt.is_file():
                raise no_poses_error(self.path, f"{gt} is missing")
            t, poses, origin = read_global_pose(gt)
            self.set_ground_truth(t, poses, gt)
        self.finish_metadata(
            bin_m=self.bin_m, range_axis="(i + 0.5)·bin_m", scan_period_s=scan_period_s,
            azimuth_sense="clockwise" if clockwise else "counter-clockwise",
            stamp="end of scan", world_origin=None if origin is None else
            {"x_m": float(origin[0]), "y_m": float(origin[1]), "z_m": float(origin[2])},
            ground_truth_file=str(gt) if self.has_poses() else None,
        )

    def scan_time_ns(self, index: int) -> int:
        return int(self.scan_ns[index])

    def scan(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        path = self.scan_paths[index]
        img = polar_axes(read_gray_png(path, "MulRan polar scan"), self.n_azimuths, path,
                         "3360 range rows × 400 azimuth columns")
        if img.shape[1] != self._n_bins:
            raise LogError(f"{path}: {img.shape[1]} range bins, expected {self._n_bins} like the first scan")
        n = self.n_azimuths
        j = np.arange(n)
        t_ns = int(self.scan_ns[index]) - self.scan_period_ns + ((j + 0.5) / n * self.scan_period_ns).astype(np.int64)
        az = j * (2.0 * math.pi / n)
        return t_ns, az, img.astype(np.float32) / np.float32(255.0), self.sense
