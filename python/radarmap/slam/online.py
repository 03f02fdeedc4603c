"""The Lambda SLAM online: measurements arrive one at a time (a server stream,
a replay) and the trajectory is known as each submap closes.

The same method as radarmap.slam.lambda_slam, step for step: a measurement
that completes a submap's distance, turn or time span closes the submap before
it; the closed submap's measurements go through the front end as one batch,
and the submap is registered, linked and checked for revisits exactly as the
batch form does. So feeding a log one measurement at a time and calling
`finish()` gives `run_slam`'s result on the whole log — one run: the choice
among runs by their passes' agreement (`SlamParams.alternatives`) needs the
whole log, so it is the batch form's alone.

What a live view needs besides: `closed` (the measurements whose poses are
estimated), `poses()` (their estimate now), `pose_now()` (the latest
measurement at the last anchor composed with its odometry or motion-model
offset) and `revision`, which counts the loop closures that re-optimised the
graph and so moved poses estimated before.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from radarmap.errors import InputError
from radarmap.mapping.carving import CarvingBackend
from radarmap.measurement import Measurement, Pose2D
from radarmap.slam import poses as P
from radarmap.slam.detections import detect, empty_detections
from radarmap.slam.lambda_slam import SlamParams, SlamResult, SubmapCutter, _Slam, finish


class OnlineSlam:
    """`odometry`: every measurement comes with the robot's odometry pose (else
    the SLAM runs on radar alone, on its motion model)."""

    def __init__(self, odometry: bool, params: SlamParams | None = None,
                 carving_params: dict[str, Any] | None = None) -> None:
        self.p = params or SlamParams()
        self.odometry = bool(odometry)
        self._backend = CarvingBackend(0.05, dict(carving_params or {}))
        self._slam = _Slam(np.zeros(0), np.zeros((0, 3)) if self.odometry else None, empty_detections(), self.p)
        self._cutter = SubmapCutter(self.p, self.odometry)
        self._pending: list[Measurement] = []
        self._pending_odo: list[tuple[float, float, float]] = []
        self._last_t_s: float | None = None
        self.received = 0

    # -- input -------------------------------------------------------------------
    def add(self, m: Measurement, odometry: Pose2D | None = None) -> tuple[int, int] | None:
        """Feed one measurement; returns the [start, end) measurement range of
        the submap this closed, or None."""
        if self._last_t_s is not None and m.t_s < self._last_t_s:
            raise InputError(f"t_s: {m.t_s} at measurement {self.received} is invalid "
                             f"(expected >= {self._last_t_s}, time order)")
        if self.odometry and odometry is None:
            raise InputError(f"odometry: missing at measurement {self.received} (t_s = {m.t_s}) is invalid "
                             "(expected an odometry pose with every measurement, as the SLAM was started with)")
        odo = (odometry.x_m, odometry.y_m, odometry.theta_rad) if self.odometry and odometry is not None else None
        closed = None
        if self._pending:
            step_m = step_rad = 0.0
            if odo is not None:
                d = P.between(np.asarray(self._pending_odo[-1]), np.asarray(odo))
                step_m, step_rad = float(np.hypot(d[0], d[1])), abs(float(d[2]))
            if self._cutter.closes(step_m, step_rad, m.t_s - self._pending[0].t_s):
                closed = self._close()
        self._pending.append(m)
        if odo is not None:
            self._pending_odo.append(odo)
        self._last_t_s = m.t_s
        self.received += 1
        return closed

    def _close(self) -> tuple[int, int]:
        ms = self._pending
        det = detect(ms, max_range_m=self.p.max_range_m, strongest=self.p.strongest,
                     min_rel_power=self.p.min_rel_power, backend=self._backend)
        a = len(self._slam.t)
        self._slam.extend(np.array([m.t_s for m in ms], dtype=np.float64),
                          np.array(self._pending_odo) if self.odometry else None, det)
        self._slam.add_submap(a, a + len(ms))
        self._pending, self._pending_odo = [], []
        return a, a + len(ms)

    def finish(self) -> SlamResult:
        """Closes the open submap and returns the result, as run_slam's one run would give it.
        Needs at least one measurement."""
        if self.received == 0:
            raise InputError("measurements: 0 is invalid (expected at least one radar measurement)")
        if self._pending:
            self._close()
        return finish(self._slam)

    # -- what a live view reads ------------------------------------------------
    @property
    def closed(self) -> int:
        """Measurements in closed submaps (their poses are estimated)."""
        return len(self._slam.t)

    @property
    def submaps(self) -> int:
        return len(self._slam.segs)

    @property
    def revision(self) -> int:
        """Loop closures that re-optimised the graph: poses() before and after differ."""
        return self._slam.reoptimized

    def poses(self) -> np.ndarray:
        """(closed, 3) the estimated robot poses of the closed submaps' measurements."""
        if not self._slam.segs:
            return np.zeros((0, 3))
        return self._slam.trajectory()

    def rows(self) -> np.ndarray:
        """(closed, 4) t_s, x_m, y_m, theta_rad of the closed submaps' measurements (trajectory.csv)."""
        return np.column_stack([self._slam.t, self.poses()]).reshape(-1, 4)

    def pose_now(self) -> np.ndarray | None:
        """The latest measurement's pose: the last anchor composed with its offset
        (odometry, or the motion model's velocity since the anchor)."""
        s = self._slam
        if not s.segs:
            return None if not self._pending_odo else np.asarray(self._pending_odo[-1])
        anchor_idx = s.segs[-1][0]
        anchor = np.asarray(s.graph.estimate[len(s.segs) - 1])
        if self.odometry:
            last = np.asarray(self._pending_odo[-1]) if self._pending_odo else s.odo[-1]
            return P.compose(anchor, P.between(s.odo[anchor_idx], last))
        dt = (self._last_t_s or 0.0) - float(s.t[anchor_idx])
        return P.compose(anchor, s._exp((s.twist * dt)[None, :])[0])

    def summary(self) -> dict[str, Any]:
        s = self._slam
        return {"submaps": self.submaps, "measurements": self.received, "odometry": self.odometry,
                "matches": s.matches, "loop_attempts": s.loop_attempts,
                "loops_at_window_edge": s.loops_at_window_edge, "loop_closures": len(s.loop_constraints),
                "revision": self.revision, "odometry_calibration": s.calibration.summary(),
                "gaps": s.gaps() if s.segs else []}


__all__ = ["OnlineSlam"]
