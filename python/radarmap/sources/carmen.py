"""CARMEN text logs (`.log`, `.log.gz`): laser scans with poses, and odometry.

Lines read (tokens separated by white space; other message types, `#`
comments and blank lines are skipped):

    FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_time host logger_time
    RLASER (same layout, a rear scanner: mount yaw π)
    ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode
                n r_1..r_n m rem_1..rem_m laser_x laser_y laser_theta
                robot_x robot_y robot_theta tv rv fwd_safety side_safety turn_axis
                ipc_time host logger_time
    ODOM x y theta tv rv accel ipc_time host logger_time

FLASER beams spread evenly over 180° from −90° to +90° inclusive
(increment π/(n−1)). FLASER has no max-range field: a scanner writes its
maximum for "no return", so `max_range_m` defaults to the largest FLASER
reading in the log (option `max_range_m` overrides). In "corrected" logs
(name contains "corrected", or option `corrected=True`) the FLASER pose is the
scan-matched pose and serves as ground truth.

`t_s` is the ipc timestamp; logs stamped in absolute Unix time (> 1e8 s) are
made relative to their first record (`metadata["t0_s"]`). Logs whose stamps are
broken (all scans share a few stamps, or time runs backwards; see
`radarmap.sources.timebase`) keep every scan in log order, spaced by the path
travelled at `speed_m_per_s` or by `scan_period_s`; the source warns once and
`metadata["timebase"]` says so. Giving either option recovers the time base of
any log. A last line cut off mid-write (or a gzip stream that ends early) is
dropped with a warning: what was logged before it is intact.
"""

from __future__ import annotations

import gzip
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import InputWarning, LogError
from radarmap.measurement import LaserScan, Pose2D
from radarmap.sources.base import Source, Trajectory, has_suffix, read_head, register_source
from radarmap.sources.timebase import check_stamps, recover_times, requested_options, warn_recovered

_MESSAGE_NAME = re.compile(r"^[A-Z][A-Z0-9_]*$")
_ABSOLUTE_TIME_S = 1e8  # timestamps above this are Unix times, not log-relative


@dataclass
class _Scan:
    line: int
    t_s: float
    robot: Pose2D
    odom: Pose2D
    angle_min_rad: float
    angle_increment_rad: float
    ranges_m: np.ndarray
    max_range_m: float | None  # None: FLASER, filled in from the whole log
    mount_yaw_rad: float
    message: str


def _open_text(path: Path):
    if path.name.lower().endswith(".gz"):
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return open(path, "rt", encoding="ascii", errors="replace")


class _Parser:
    """Parses one log; every failure names the file, line, field and value."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.scans: list[_Scan] = []
        self.odom: list[tuple[float, float, float, float]] = []
        self.odom_lines: list[int] = []
        self.skipped: dict[str, int] = {}
        self.lineno = 0

    def fail(self, what: str) -> LogError:
        return LogError(f"{self.path}: line {self.lineno}: {what}")

    def floats(self, tokens: list[str], start: int, count: int, field: str) -> np.ndarray:
        if len(tokens) < start + count:
            raise self.fail(
                f"{tokens[0]} has {len(tokens)} fields, expected at least {start + count} "
                f"(truncated line?)"
            )
        chunk = tokens[start : start + count]
        try:
            return np.array(chunk, dtype=np.float64)
        except ValueError:
            bad = next(i for i, t in enumerate(chunk) if not _is_float(t))
            raise self.fail(f"{tokens[0]} {field} value {chunk[bad]!r} is not a number") from None

    def count(self, tokens: list[str], index: int, field: str) -> int:
        if len(tokens) <= index:
            raise self.fail(f"{tokens[0]} ends before its {field} (truncated line?)")
        try:
            n = int(tokens[index])
        except ValueError:
            raise self.fail(f"{tokens[0]} {field} {tokens[index]!r} is not an integer") from None
        if n < 0:
            raise self.fail(f"{tokens[0]} {field} {n} is negative")
        return n

    def check_end(self, tokens: list[str], used: int) -> None:
        # trailing host name + logger time are optional in some writers, extra numbers are not
        if len(tokens) > used + 2:
            raise self.fail(f"{tokens[0]} has {len(tokens)} fields, expected {used + 2}")

    def parse(self) -> None:
        # A bad line is an error unless it is the last one: a log cut off mid-write ends in half a line.
        cut: LogError | None = None
        try:
            with _open_text(self.path) as f:
                for self.lineno, line in enumerate(f, start=1):
                    if cut is not None and line.strip():
                        raise cut
                    try:
                        self.parse_line(line)
                    except LogError as exc:
                        cut = exc
        except (EOFError, gzip.BadGzipFile) as exc:
            if not self.scans:
                raise LogError(f"{self.path}: after line {self.lineno}: file is truncated or corrupt ({exc})") from None
            warnings.warn(f"{self.path}: the compressed stream ends after line {self.lineno} ({exc}); "
                          f"the {self.lineno} lines before are used", InputWarning, stacklevel=4)
            return
        except OSError as exc:
            raise LogError(f"{self.path}: after line {self.lineno}: file is truncated or corrupt ({exc})") from None
        if cut is not None:
            warnings.warn(f"{cut}; it is the last line (a log cut off mid-write?) and is dropped",
                          InputWarning, stacklevel=4)

    def parse_line(self, line: str) -> None:
        tokens = line.split()
        if not tokens or tokens[0].startswith("#"):
            return
        name = tokens[0]
        if name in ("FLASER", "RLASER"):
            self.parse_flaser(tokens)
        elif name == "ROBOTLASER1":
            self.parse_robotlaser(tokens)
        elif name == "ODOM":
            v = self.floats(tokens, 1, 6, "x y theta tv rv accel")
            t = self.floats(tokens, 7, 1, "ipc_time")[0]
            self.check_end(tokens, 8)
            self.odom.append((float(t), *map(float, v[:3])))
            self.odom_lines.append(self.lineno)
        elif _MESSAGE_NAME.match(name):
            self.skipped[name] = self.skipped.get(name, 0) + 1
        else:
            raise self.fail(f"unrecognised record {name[:20]!r}; expected a CARMEN message name")

    def parse_flaser(self, tokens: list[str]) -> None:
        n = self.count(tokens, 1, "beam count")
        if n < 2:
            raise self.fail(f"{tokens[0]} beam count {n}, expected at least 2")
        ranges = self.floats(tokens, 2, n, "range")
        pose = self.floats(tokens, 2 + n, 6, "pose")
        t = self.floats(tokens, 8 + n, 1, "ipc_time")[0]
        self.check_end(tokens, 9 + n)
        self.finite(pose, "pose")
        rear = tokens[0] == "RLASER"
        self.scans.append(
            _Scan(
                line=self.lineno,
                t_s=float(t),
                robot=Pose2D(*map(float, pose[:3])),
                odom=Pose2D(*map(float, pose[3:6])),
                angle_min_rad=-math.pi / 2,
                angle_increment_rad=math.pi / (n - 1),
                ranges_m=ranges,
                max_range_m=None,
                mount_yaw_rad=math.pi if rear else 0.0,
                message=tokens[0],
            )
        )

    def parse_robotlaser(self, tokens: list[str]) -> None:
        cfg = self.floats(tokens, 2, 5, "start_angle fov resolution max_range accuracy")
        n = self.count(tokens, 8, "beam count")
        ranges = self.floats(tokens, 9, n, "range")
        m = self.count(tokens, 9 + n, "remission count")
        k = 10 + n + m
        poses = self.floats(tokens, k, 6, "laser/robot pose")
        t = self.floats(tokens, k + 11, 1, "ipc_time")[0]
        self.check_end(tokens, k + 12)
        self.finite(poses, "pose")
        lx, ly, lth, rx, ry, rth = map(float, poses)
        self.scans.append(
            _Scan(
                line=self.lineno,
                t_s=float(t),
                # the scan is exact from the laser pose; the robot pose goes to extra
                robot=Pose2D(lx, ly, lth),
                odom=Pose2D(rx, ry, rth),
                angle_min_rad=float(cfg[0]),
                angle_increment_rad=float(cfg[2]),
                ranges_m=ranges,
                max_range_m=float(cfg[3]),
                mount_yaw_rad=0.0,
                message="ROBOTLASER1",
            )
        )

    def finite(self, values: np.ndarray, field: str) -> None:
        if not np.all(np.isfinite(values)):
            raise self.fail(f"{field} {values.tolist()} is not finite")


def _fix_time_base(path: Path, scans: list[_Scan], odom: np.ndarray, odom_lines: list[int],
                   speed_m_per_s: float | None, scan_period_s: float | None) -> dict[str, Any]:
    """Checks the stamps of the front scans in log order (a rear scanner shares its front's stamps); where they
    are broken, or a recovery was asked for, re-stamps every record in place and says how."""
    front = [s for s in scans if s.mount_yaw_rad == 0.0] or scans
    check = check_stamps(np.array([s.t_s for s in front]))
    asked = speed_m_per_s is not None or scan_period_s is not None
    if not (check.broken or asked):
        if check.n_backwards:
            t = np.array([s.t_s for s in front])
            i = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
            warnings.warn(f"{path}: line {front[i].line}: time goes back from {t[i - 1]:.6f} to {t[i]:.6f} s "
                          f"({check.n_backwards} such scans); the records are put in time order",
                          InputWarning, stacklevel=4)
        return {"recovered": False, "n_scans": check.n_scans, "n_distinct": check.n_distinct,
                "n_backwards": check.n_backwards}
    xy = np.array([(s.robot.x_m, s.robot.y_m) for s in front])
    theta = np.array([s.robot.theta_rad for s in front])
    t_front, method = recover_times(xy, theta, speed_m_per_s=speed_m_per_s, scan_period_s=scan_period_s)
    # Every other record (rear scans, odometry) is placed by where it sits in the log between front scans.
    lines = np.array([s.line for s in front], dtype=np.float64)
    for s in scans:
        s.t_s = float(np.interp(s.line, lines, t_front))
    if odom.shape[0]:
        odom[:, 0] = np.interp(np.array(odom_lines, dtype=np.float64), lines, t_front)
    if check.broken:
        return warn_recovered(path, check, method)
    return {"recovered": True, "method": method, "asked": True, "n_scans": check.n_scans,
            "n_distinct": check.n_distinct}


def _is_float(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


@register_source
class CarmenSource(Source):
    """A CARMEN log; yields `LaserScan` records (robot = logged/corrected pose,
    extra = {"odom": Pose2D, "line": int, "message": str})."""

    kind = "carmen"
    extensions = (".log", ".log.gz")

    @classmethod
    def can_open(cls, path: Path) -> bool:
        if not path.is_file() or not has_suffix(path, cls.extensions):
            return False
        head = read_head(path, 2)
        if path.name.lower().endswith(".gz"):
            return head == b"\x1f\x8b"
        return head[:1].isascii()

    def __init__(self, path: str | Path, *, max_range_m: float | None = None,
                 corrected: bool | None = None, speed_m_per_s: float | None = None,
                 scan_period_s: float | None = None, **options: Any) -> None:
        super().__init__(path, **options)
        parser = _Parser(self.path)
        parser.parse()
        if not parser.scans:
            raise LogError(f"{self.path}: no FLASER, RLASER or ROBOTLASER1 lines; expected laser scans")
        scans = parser.scans
        flaser = [s for s in scans if s.max_range_m is None]
        if max_range_m is None and flaser:
            max_range_m = float(max(float(s.ranges_m.max()) for s in flaser))
        for s in flaser:
            s.max_range_m = max_range_m
        odom = np.array(parser.odom, dtype=np.float64).reshape(-1, 4)
        requested = requested_options()
        speed_m_per_s = requested.get("speed_m_per_s") if speed_m_per_s is None else speed_m_per_s
        scan_period_s = requested.get("scan_period_s") if scan_period_s is None else scan_period_s
        timebase = _fix_time_base(self.path, scans, odom, parser.odom_lines, speed_m_per_s, scan_period_s)
        order = np.argsort([s.t_s for s in scans], kind="stable")
        self._scans = [scans[i] for i in order]
        self._odom = odom[np.argsort(odom[:, 0], kind="stable")]
        t_first = self._scans[0].t_s
        self.t0_s = t_first if t_first > _ABSOLUTE_TIME_S else 0.0
        self.corrected = ("corrected" in self.path.name.lower()) if corrected is None else corrected
        counts: dict[str, int] = {}
        for s in scans:
            counts[s.message] = counts.get(s.message, 0) + 1
        self.metadata.update(
            kind=self.kind,
            frame="world",
            n_records=len(scans),
            n_scans=len(scans),
            scans_by_message=counts,
            n_odom=int(self._odom.shape[0]),
            skipped_messages=parser.skipped,
            max_range_m=max_range_m,
            corrected=self.corrected,
            t0_s=self.t0_s,
            duration_s=float(self._scans[-1].t_s - self._scans[0].t_s),
            timebase=timebase,
        )

    def measurements(self) -> Iterator[LaserScan]:
        for s in self._scans:
            yield LaserScan(
                t_s=s.t_s - self.t0_s,
                robot=s.robot,
                angle_min_rad=s.angle_min_rad,
                angle_increment_rad=s.angle_increment_rad,
                ranges_m=s.ranges_m,
                max_range_m=float(s.max_range_m),
                mount_yaw_rad=s.mount_yaw_rad,
                extra={"odom": s.odom, "line": s.line, "message": s.message},
            )

    def trajectory(self) -> Trajectory:
        """Pose of every scan (front scans only when there are rear ones too)."""
        scans = [s for s in self._scans if s.mount_yaw_rad == 0.0] or self._scans
        arr = np.array([(s.t_s - self.t0_s, s.robot.x_m, s.robot.y_m, s.robot.theta_rad)
                        for s in scans], dtype=np.float64)
        return Trajectory(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3])

    def odometry(self) -> Trajectory:
        """The raw ODOM records (odometry frame, not corrected)."""
        o = self._odom
        return Trajectory(o[:, 0] - self.t0_s, o[:, 1], o[:, 2], o[:, 3])

    def ground_truth_poses(self) -> Trajectory | None:
        return self.trajectory() if self.corrected else None
