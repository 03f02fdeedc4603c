"""`--poses slam`: a log's records re-posed by the SLAM's trajectory.

`SlamSource` wraps a source opened with its odometry track (a radarmap MCAP
log with /robot/pose_odom_2d) or, where the log has none, with poses the SLAM
never reads (radar alone on the motion model). On the first `measurements()`
it reads every record, runs radarmap.slam.lambda_slam, and then yields the
measurements with the estimated robot poses (laser scans at the trajectory
interpolated to their time; odometry records dropped). `result` holds the
SlamResult; `map_metadata()` what goes into config.yaml. Navtech sources go to
radarmap.slam.spinning.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Any, Iterator

import numpy as np

from radarmap.errors import InputError
from radarmap.measurement import LaserScan, Measurement, OdometryPose, Pose2D
from radarmap.pose_interp import interpolate_poses

SPINNING_KINDS = ("oxford-radar", "boreas-radar", "mulran-radar", "radiate", "navtech")


class SlamGapWarning(UserWarning):
    """The radar saw too little for a while; the SLAM bridged it on odometry or its motion model."""


def _interp_pose(t: np.ndarray, poses: np.ndarray, t_s: float) -> Pose2D:
    """The pose at `t_s` on the track (t, poses); the end poses beyond its ends."""
    return Pose2D(*map(float, interpolate_poses(np.array([t_s]), t, poses, beyond="clamp")[0]))


class SlamSource:
    def __init__(self, inner: Any, has_odometry: bool, params: Any = None) -> None:
        self.inner = inner
        self.has_odometry = has_odometry
        self.params = params
        self.kind = getattr(inner, "kind", "unknown")
        self.metadata = dict(getattr(inner, "metadata", {}) or {})
        self.metadata["poses"] = "slam"
        self.result: Any = None

    def __len__(self) -> int:
        return len(self.inner)  # type: ignore[arg-type]

    def _run(self) -> list[Any]:
        from radarmap.slam.lambda_slam import run_slam

        records = [r for r in self.inner.measurements() if not isinstance(r, OdometryPose)]
        ms = [r for r in records if isinstance(r, Measurement)]
        if not ms:
            return records
        odo = np.array([[m.robot.x_m, m.robot.y_m, m.robot.theta_rad] for m in ms]) if self.has_odometry else None
        self.result = run_slam(ms, odo, self.params)
        for g in self.result.gaps:
            warnings.warn(SlamGapWarning(
                f"slam: the radar saw too little from t = {g['t_start_s']:.1f} s to {g['t_end_s']:.1f} s "
                f"({g['measurements']} measurements); bridged on "
                f"{'odometry' if self.has_odometry else 'the motion model'}"), stacklevel=2)
        return records

    def measurements(self) -> Iterator[Any]:
        records = self._run()
        if self.result is None:
            yield from records
            return
        t, poses = self.result.t_s, self.result.poses
        k = 0
        for r in records:
            if isinstance(r, Measurement):
                p = poses[k]
                k += 1
                yield replace(r, robot=Pose2D(float(p[0]), float(p[1]), float(p[2])))
            elif isinstance(r, LaserScan):
                yield replace(r, robot=_interp_pose(t, poses, r.t_s))
            else:
                yield r

    def trajectory_rows(self) -> np.ndarray | None:
        """(n, 4) t, x, y, θ of the estimated trajectory (None before the run)."""
        return None if self.result is None else self.result.rows()

    def map_metadata(self) -> dict[str, Any]:
        """The SLAM's summary for config.yaml (None before the run)."""
        if self.result is None:
            return {}
        return {"slam": {**self.result.summary(), "params": self.result.params}}


def open_slam_source(source: Any, log: Any) -> Any:
    """`source` (opened with its odometry when the log has it) wrapped for --poses slam."""
    kind = getattr(source, "kind", "unknown")
    if kind in SPINNING_KINDS or str(kind).startswith("navtech"):
        try:
            from radarmap.slam import spinning  # type: ignore[attr-defined]
        except ImportError:
            raise InputError(f"--poses: 'slam' is invalid for {log} (a spinning-radar {kind} source; its radar "
                             "odometry, radarmap.slam.spinning, is not in this build; expected a Lambda log)") from None
        return spinning.open_slam_source(source, log)
    has_odo = getattr(source, "options", {}).get("poses") == "odometry"
    return SlamSource(source, has_odo)
