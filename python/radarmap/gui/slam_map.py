"""The live map on SLAM poses (`radarmap gui --poses slam`).

Every measurement goes to radarmap.slam.online.OnlineSlam. When it closes a
submap, that submap's measurements are mapped at their estimated poses. When
a loop closure re-optimises the graph, every pose estimated before moves, so
the map is rebuilt from all measurements at the new poses — on a thread of its
own, so the stream is never held up; until it is done the page keeps the map
it has, and submaps closed meanwhile are added to the new map before it is
shown. The map therefore trails the stream by the open submap (at most
`submap_s`, 6 s, or `submap_m` driven).

Memory: every measurement is kept for the rebuilds (its profile and raw IF,
≈ 2.5 kB at Table 4.1).
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from radarmap.measurement import Measurement, Pose2D, reposed

if TYPE_CHECKING:
    from radarmap.slam.online import OnlineSlam


class SlamMap:
    """`make_mapper`: a new empty Mapper. `lock`: the lock its owner holds while
    calling `add` and reading `mapper` (the rebuild thread takes it to swap)."""

    def __init__(self, make_mapper: Callable[[], Any], lock: threading.RLock, params: Any = None) -> None:
        self._make_mapper = make_mapper
        self._lock = lock
        self._params = params
        self.slam: OnlineSlam | None = None   # made with the first measurement (odometry or not)
        self.records: list[Measurement] = []
        self.mapper = make_mapper()
        self.mapped = 0              # records[:mapped] are in `mapper`
        self.map_revision = 0        # the SLAM revision `mapper`'s poses belong to
        self.version = 0             # bumps whenever `mapper` changes
        self.rebuilds = 0
        self.error = ""
        self._thread: threading.Thread | None = None
        self._closed = False

    def add(self, m: Measurement, odometry: Pose2D | None) -> bool:
        """Feed one measurement (caller holds the lock); True when the map changed."""
        if self.slam is None:
            from radarmap.slam.online import OnlineSlam  # gtsam loads only with --poses slam

            self.slam = OnlineSlam(odometry=odometry is not None, params=self._params)
        closed = self.slam.add(m, odometry)
        self.records.append(m)
        if closed is None:
            return False
        if self.slam.revision != self.map_revision or self.rebuilding:
            self._start_rebuild()
            return False
        a, b = closed
        for rec in reposed(self.records[a:b], self.slam.poses()[a:b]):
            self.mapper.integrate(rec)
        self.mapped = b
        self.version += 1
        return True

    @property
    def rebuilding(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _start_rebuild(self) -> None:
        if self.rebuilding or self._closed:
            return  # the running rebuild catches up when it finishes
        assert self.slam is not None
        n, poses, rev = self.slam.closed, self.slam.poses(), self.slam.revision
        ms = self.records[:n]
        self._thread = threading.Thread(target=self._rebuild, args=(ms, poses, rev), daemon=True,
                                        name="gui-slam-rebuild")
        self._thread.start()

    def _rebuild(self, ms: list[Measurement], poses: np.ndarray, rev: int) -> None:
        try:
            mapper = self._make_mapper()
            for rec in reposed(ms, poses):
                if self._closed:
                    return
                mapper.integrate(rec)
        except Exception as exc:  # a rebuild failure must not stop the live view; it is reported
            with self._lock:
                self.error = f"slam map rebuild: {type(exc).__name__}: {exc}"
            return
        with self._lock:
            assert self.slam is not None
            self._thread = None
            if self.slam.revision != rev:
                self._start_rebuild()   # the graph moved again meanwhile
                return
            n = len(ms)
            done = self.slam.closed
            for rec in reposed(self.records[n:done], self.slam.poses()[n:done]):
                mapper.integrate(rec)
            self.mapper, self.mapped, self.map_revision = mapper, done, rev
            self.version += 1
            self.rebuilds += 1

    def wait(self, timeout_s: float = 60.0) -> bool:
        """Until no rebuild runs (tests, saving the map); False on timeout."""
        t = self._thread
        while t is not None:
            t.join(timeout_s)
            if t.is_alive():
                return False
            with self._lock:
                t = self._thread
        return True

    def close(self) -> None:
        self._closed = True

    def pose_now(self) -> np.ndarray | None:
        return None if self.slam is None else self.slam.pose_now()

    def trajectory_xy(self) -> np.ndarray:
        """(n, 2) the estimated positions: the closed submaps, then the latest pose."""
        if self.slam is None:
            return np.zeros((0, 2))
        xy = self.slam.poses()[:, :2]
        now = self.slam.pose_now()
        return xy if now is None else np.vstack([xy, now[None, :2]])

    def summary(self) -> dict[str, Any]:
        out = dict(self.slam.summary()) if self.slam is not None else {"submaps": 0, "measurements": 0}
        out.update(mapped=self.mapped, rebuilds=self.rebuilds, rebuilding=self.rebuilding, error=self.error)
        return out


__all__ = ["SlamMap"]
