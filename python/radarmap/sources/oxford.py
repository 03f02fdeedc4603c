"""Oxford Radar RobotCar polar scans (Navtech CTS350-X), one Measurement per azimuth.

Directory layout: `radar/<timestamp_us>.png`, `radar.timestamps` (one
`<timestamp_us> <valid>` line per scan) and optionally
`gt/radar_odometry.csv`. Each PNG row is one azimuth: bytes 0–7 int64
timestamp (µs, little-endian), 8–9 uint16 encoder angle (×2π/5600), 10 valid
flag (255), 11… power per range bin (value/255).

Ranges: bin i covers [i·0.0438, (i+1)·0.0438) m and is reported at its centre,
`range_m = (i + 0.5)·0.0438` (the dataset SDK samples bin centres the same way).
The bin size barely matters for the overlap check below (0.0432/0.0438/0.0444 m:
median residual 0.209/0.209/0.212 m).

Frames: Oxford uses x forward, y right, z down; the Navtech azimuth turns
clockwise seen from above. In radarmap's frame (y left, z up,
counter-clockwise) that gives `pan_rad = −azimuth` and odometry (x, −y, −yaw).
The radar sits at the vehicle origin, mount yaw 0 (height unknown: z 0).

Direction convention of `radar_odometry.csv`, checked by overlap: take range
peaks (power ≥ 80/255, local maximum over ±3 bins, beyond 3 m; ≈2100–2500 per
scan), place each in the world with the azimuth's interpolated pose, and
measure each scan's nearest-neighbour distance to the previous scan (points
within 60 m), averaged over the 10 consecutive pairs:

    row = pose of the later (source) scan in the earlier (destination) scan's frame,
          P_source = P_destination ∘ (x, y, yaw):   median 0.209 m, 62.7 % within 0.3 m
    row = the inverse (P_source = P_destination ∘ (x, y, yaw)⁻¹):
                                                     median 0.634–0.722 m, 23–26 % within 0.3 m

so rows are T_destination←source (the car moves forward, x ≈ +2.5 … +1.6 m).
Overlap cannot tell a mirrored world from the real one (flipping y/yaw of the
odometry and the azimuth sense together gives the same 0.209 m; flipping only
one of them gives 0.265 m), so the handedness follows the dataset's documented
frames as stated above. Motion compensation (a pose per azimuth, interpolated
in time) changes the residual only slightly (0.213 → 0.209 m) but is cheap,
so it is on.

Poses: each row's pose belongs to its `source_timestamp` (the middle of the
scan, ≈126 ms after the scan's file timestamp). The chain is expressed so that
the first scan's pose is the world origin; an azimuth's pose is interpolated
linearly in time between chained poses (extrapolated at the ends with the
nearest segment's velocity). Without `gt/radar_odometry.csv` every pose is the
origin and `ground_truth_poses()` is None.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import LogError
from radarmap.measurement import Measurement, Pose2D, SensorMount
from radarmap.pose_interp import interpolate_poses
from radarmap.sources.base import Source, Trajectory, register_source, slice_bounds
from radarmap.sources.navtech import NAVTECH_PROFILE_MODEL
from radarmap.sources.timebase import StampOrder

ENCODER_SIZE = 5600
BIN_M = 0.0438
BEAMWIDTH_RAD = math.radians(1.8)
_META_COLS = 11
_GT_COLUMNS = ("source_timestamp", "destination_timestamp", "x", "y", "yaw",
               "source_radar_timestamp", "destination_radar_timestamp")


def load_polar_png(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(timestamps_us int64, azimuth_rad float64, valid bool, power float32 in [0,1])."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            raw = np.asarray(im.convert("L") if im.mode != "L" else im)
    except (OSError, ValueError) as exc:
        raise LogError(f"{path}: cannot read polar radar PNG ({exc})") from None
    if raw.ndim != 2 or raw.shape[1] <= _META_COLS:
        raise LogError(f"{path}: image shape {raw.shape}, expected rows × (11 + bins) 8-bit")
    raw = np.ascontiguousarray(raw, dtype=np.uint8)
    t_us = raw[:, 0:8].copy().view("<i8")[:, 0]
    azimuth_rad = raw[:, 8:10].copy().view("<u2")[:, 0] * (2.0 * math.pi / ENCODER_SIZE)
    valid = raw[:, 10] == 255
    power = raw[:, _META_COLS:].astype(np.float32) / np.float32(255.0)
    return t_us, azimuth_rad, valid, power


def _read_timestamps(path: Path, metadata: dict) -> np.ndarray:
    """The scans' stamps in file order; repeats are counted into `metadata` and said once."""
    stamps = []
    with open(path, "rt", encoding="ascii", errors="replace") as f:
        for lineno, line in enumerate(f, start=1):
            tokens = line.split()
            if not tokens:
                continue
            try:
                stamps.append(int(tokens[0]))
            except ValueError:
                raise LogError(
                    f"{path}: line {lineno}: timestamp {tokens[0][:30]!r} is not an integer (µs)"
                ) from None
    if not stamps:
        raise LogError(f"{path}: no scan timestamps; expected one '<timestamp_us> 1' line per scan")
    order = StampOrder(path, "radar.timestamps")
    for i, t in enumerate(stamps):
        order.add(t, f"scan {i + 1}")
    order.report(metadata)
    return np.array(stamps, dtype=np.int64)


def _compose(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    c, s = math.cos(p[2]), math.sin(p[2])
    return np.array([p[0] + c * d[0] - s * d[1], p[1] + s * d[0] + c * d[1], p[2] + d[2]])


def _relative(origin: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Poses `p` (N,3) expressed in the frame of pose `origin`."""
    c, s = math.cos(origin[2]), math.sin(origin[2])
    dx, dy = p[:, 0] - origin[0], p[:, 1] - origin[1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, p[:, 2] - origin[2]])


def chain_radar_odometry(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chain the rows of radar_odometry.csv.

    Returns (t_us of each pose, poses (N,3) in radarmap's frame with the first
    row's destination at the origin, radar timestamps of those poses).
    """
    try:
        f = open(path, newline="", encoding="ascii", errors="replace")
    except OSError as exc:
        raise LogError(f"{path}: cannot open ground-truth odometry ({exc})") from None
    with f:
        reader = csv.DictReader(f)
        missing = [c for c in _GT_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise LogError(f"{path}: line 1: missing columns {missing}; expected {list(_GT_COLUMNS)}")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            try:
                rows.append((int(row["source_timestamp"]), int(row["destination_timestamp"]),
                             float(row["x"]), float(row["y"]), float(row["yaw"]),
                             int(row["source_radar_timestamp"]),
                             int(row["destination_radar_timestamp"]), lineno))
            except (TypeError, ValueError):
                raise LogError(f"{path}: line {lineno}: non-numeric or missing field in {row}") from None
    if not rows:
        raise LogError(f"{path}: no odometry rows")
    rows.sort(key=lambda r: r[5])
    t_us = [rows[0][1]]
    radar_us = [rows[0][6]]
    poses = [np.zeros(3)]
    for src_t, dst_t, x, y, yaw, src_r, dst_r, lineno in rows:
        if dst_r != radar_us[-1]:
            raise LogError(f"{path}: line {lineno}: destination_radar_timestamp {dst_r} does not "
                           f"continue the chain; expected {radar_us[-1]}")
        # T_destination←source, Oxford y right/yaw clockwise → radarmap y left/ccw
        poses.append(_compose(poses[-1], np.array([x, -y, -yaw])))
        t_us.append(src_t)
        radar_us.append(src_r)
    return np.array(t_us, dtype=np.int64), np.array(poses), np.array(radar_us, dtype=np.int64)


@register_source
class OxfordRadarSource(Source):
    """A directory of Oxford Radar RobotCar polar scans; see the module docstring."""

    kind = "oxford-radar"
    extensions = ("<dir with radar/*.png and radar.timestamps>",)

    @classmethod
    def can_open(cls, path: Path) -> bool:
        return path.is_dir() and (path / "radar.timestamps").is_file() and (path / "radar").is_dir()

    def __init__(self, path: str | Path, *, bin_m: float = BIN_M,
                 beamwidth_rad: float = BEAMWIDTH_RAD, include_invalid: bool = False,
                 mount_z_m: float = 0.0, **options: Any) -> None:
        super().__init__(path, **options)
        self.bin_m = float(bin_m)
        self.beamwidth_rad = float(beamwidth_rad)
        self.include_invalid = include_invalid
        self.mount = SensorMount(x_m=0.0, y_m=0.0, z_m=mount_z_m, yaw_rad=0.0)
        self.scan_stamps_us = _read_timestamps(self.path / "radar.timestamps", self.metadata)
        self.scan_paths = [self.path / "radar" / f"{t}.png" for t in self.scan_stamps_us]
        missing = [p for p in self.scan_paths if not p.is_file()]
        if missing:
            raise LogError(f"{missing[0]}: listed in radar.timestamps but missing "
                           f"({len(missing)} scans missing)")
        self.t0_us = int(self.scan_stamps_us[0])
        gt = self.path / "gt" / "radar_odometry.csv"
        if gt.is_file():
            pose_t, poses, radar_t = chain_radar_odometry(gt)
            where = np.nonzero(radar_t == self.t0_us)[0]
            if len(where) == 0:
                raise LogError(f"{gt}: no row for the first scan {self.t0_us}; "
                               f"expected source_radar_timestamp {self.t0_us}")
            self._pose_t_us = pose_t
            self._poses = _relative(poses[where[0]], poses)  # first scan = world origin
            uncovered = [int(t) for t in self.scan_stamps_us if t not in set(radar_t.tolist())]
            if uncovered:
                raise LogError(f"{gt}: no odometry for scan {uncovered[0]} "
                               f"({len(uncovered)} scans without a row)")
        else:
            self._pose_t_us = np.array([self.t0_us], dtype=np.int64)
            self._poses = np.zeros((1, 3))
        self._has_gt = gt.is_file()
        with_bins = load_polar_png(self.scan_paths[0])[3].shape
        self.n_azimuths, self.n_bins = int(with_bins[0]), int(with_bins[1])
        self.range_m = ((np.arange(self.n_bins) + 0.5) * self.bin_m).astype(np.float32)
        self.range_m.flags.writeable = False
        self.metadata.update(
            kind=self.kind, frame="world (first scan's pose = origin)",
            n_scans=len(self.scan_paths), n_azimuths_per_scan=self.n_azimuths,
            n_bins=self.n_bins, n_records=len(self.scan_paths) * self.n_azimuths,
            bin_m=self.bin_m, range_offset="bin centre: (i + 0.5)·bin_m",
            beamwidth_rad=self.beamwidth_rad, t0_us=self.t0_us,
            ground_truth=self._has_gt, sensor="Navtech CTS350-X",
            profile_model=dict(NAVTECH_PROFILE_MODEL),
        )

    def scan(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Raw arrays of scan `index`: (t_us, azimuth_rad, valid, power[az, bin])."""
        t_us, az, valid, power = load_polar_png(self.scan_paths[index])
        if power.shape[1] != self.n_bins:
            raise LogError(f"{self.scan_paths[index]}: {power.shape[1]} range bins, "
                           f"expected {self.n_bins} like the first scan")
        return t_us, az, valid, power

    def azimuth_poses(self, t_us: np.ndarray) -> np.ndarray:
        """(N,3) poses x, y, theta at the given µs timestamps."""
        return interpolate_poses(np.asarray(t_us, dtype=np.int64), self._pose_t_us, self._poses)

    def measurements(self) -> Iterator[Measurement]:
        return self._scans(0, len(self.scan_paths))

    def measurements_slice(self, k: int, n: int) -> Iterator[Measurement]:
        """The azimuths of scans [k·N/n, (k+1)·N/n): only those PNGs are read. `seq`
        counts from 0 within the part."""
        return self._scans(*slice_bounds(len(self.scan_paths), k, n))

    def _scans(self, first: int, end: int) -> Iterator[Measurement]:
        seq = 0
        for i in range(first, end):
            t_us, az, valid, power = self.scan(i)
            poses = self.azimuth_poses(t_us)
            pan = np.angle(np.exp(-1j * az))  # clockwise azimuth → ccw pan in (−π, π]
            order = np.argsort(t_us, kind="stable")
            for k in order:
                if not (valid[k] or self.include_invalid):
                    continue
                yield Measurement(
                    seq=seq,
                    t_s=(int(t_us[k]) - self.t0_us) * 1e-6,
                    robot=Pose2D(float(poses[k, 0]), float(poses[k, 1]), float(poses[k, 2])),
                    mount=self.mount,
                    pan_rad=float(pan[k]),
                    beamwidth_rad=self.beamwidth_rad,
                    range_m=self.range_m,
                    profile=power[k],
                )
                seq += 1

    def ground_truth_poses(self) -> Trajectory | None:
        if not self._has_gt:
            return None
        t = (self._pose_t_us - self.t0_us) * 1e-6
        p = self._poses
        return Trajectory(t, p[:, 0].copy(), p[:, 1].copy(), p[:, 2].copy())
