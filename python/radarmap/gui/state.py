"""What the GUI shows, built from every record a source delivers: the latest
profile, a ring of waterfall rows, the map (a Mapper fed every measurement),
the trajectory, the last laser scan and the counters of the status panel.

Sources call `ingest()` from their own thread at the full sensor rate; the
web side takes `tick(cursor)` snapshots (all rows since the connection's
cursor, the latest profile with its detections) and `map_image()` at its own,
slower pace. Drawing is decimated, data is not: every measurement reaches the
mapper, the recorder and the waterfall ring.
"""

from __future__ import annotations

import base64
import io
import logging
import math
import threading
import time
from collections import deque
from dataclasses import replace
from typing import Any

import numpy as np

from radarmap._core import SensorConfig
from radarmap.gui.slam_map import SlamMap
from radarmap.gui.two_pass import TwoPassView
from radarmap.measurement import LaserScan, Measurement, Pose2D

log = logging.getLogger(__name__)

DB_FLOOR = -10.0   # waterfall colour scale: DB_FLOOR → 0, DB_CEIL → 255
DB_CEIL = 70.0
RING_ROWS = 2048   # waterfall rows kept for slow connections (≈ 8 s at 256/s)
MAX_TRAJECTORY = 20000
MAP_MAX_PIXELS = 640  # longest side of the map image sent to the page
DETECTOR = {"method": "os-cfar", "pfa": 1e-3}


def amplitude_db(profile: np.ndarray) -> np.ndarray:
    a = np.asarray(profile, dtype=np.float32)
    return (20.0 * np.log10(np.maximum(a, 1e-2))).astype(np.float32)


def derived(config: SensorConfig) -> dict[str, float]:
    """The quantities the configuration form shows (crates/radarmap-core/src/config.rs)."""
    return {
        "range_bin_m": config.range_bin_m,
        "min_range_m": config.min_range_m,
        "max_range_m": config.max_range_m,
        "max_measurement_rate_hz": config.max_measurement_rate_hz,
        "measurement_duration_s": config.measurement_duration_s,
        "sweep_duration_s": config.sweep_duration_s,
        "sample_rate_hz": config.sample_rate_hz,
        "n_bins": config.n_bins,
    }


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


RECENT_REVISIONS = 8     # configurations kept for frames still in flight after a change
LIVE_CARVING_PASSES = 1  # docs/gui.md: with --poses slam arc-carving maps online, one pass


class GuiState:
    def __init__(self, mapper_options: dict | None = None, viewer: Any = None, recorder: Any = None) -> None:
        self.lock = threading.RLock()
        self.mapper_options = dict(mapper_options or {})
        self.viewer = viewer
        self.recorder = recorder
        self.config = SensorConfig()
        self.revision = 0
        # Recent revisions' configurations: frames acquired before a change are
        # still arriving after it, and a recording started then must hold theirs too.
        self.configs: dict[int, SensorConfig] = {}
        self.config_version = 0   # bumps on every change the page must show
        self.server_status: dict[str, Any] = {}
        self.source_info: dict[str, Any] = {}
        self.error: str = ""
        self.reset()

    # -- lifecycle -----------------------------------------------------------
    def reset(self) -> None:
        """Forget everything drawn (a replay seek, a new source)."""
        from radarmap.mapping import DEFAULT_ALGORITHM, Mapper

        with self.lock:
            o = self.mapper_options
            algorithm = o.get("algorithm") or DEFAULT_ALGORITHM
            params = dict(o.get("params") or {})
            resolution_m = o.get("resolution_m") or 0.05
            # arc-carving with two (or three) passes, the default: the live map is their
            # map of the stream so far, run in the background on forks of the mapper
            # (gui/two_pass.py; the first pass as the looks came stands in until the
            # first run is done) — the map `radarmap map` makes of a recording of the
            # stream, and the one saved. With --poses slam the map follows the SLAM's
            # estimate and maps online.
            self._live_two_pass = (algorithm == "arc-carving" and o.get("poses") != "slam"
                                   and params.get("passes", 2) != LIVE_CARVING_PASSES)
            if algorithm == "arc-carving" and not self._live_two_pass:
                params.setdefault("passes", LIVE_CARVING_PASSES)

            def make_mapper() -> Any:
                return Mapper(resolution_m=resolution_m, algorithm=algorithm, **params)

            self._mapper = make_mapper()
            # A new view: a run over the old stream that finishes after this reset is not shown.
            self._two_pass = TwoPassView(lambda m, v: render_map_image(m, v, "two-pass"))
            self._two_pass_shown: int | None = None
            self._map_version = 0
            old = getattr(self, "slam_map", None)
            if old is not None:
                old.close()
            # --poses slam: the map is built on the SLAM's estimate (gui/slam_map.py).
            self.slam_map = SlamMap(make_mapper, self.lock) if o.get("poses") == "slam" else None
            self.ring: deque[tuple[int, np.ndarray]] = deque(maxlen=RING_ROWS)
            self.row_seq = 0
            self.latest: Measurement | None = None
            self.latest_db: np.ndarray | None = None
            self.trajectory: list[tuple[float, float]] = []
            self.laser_xy: np.ndarray | None = None
            self.laser_version = 0
            self._map_cache: tuple[int, dict] | None = None
            self.frames = 0
            self.laser_scans = 0
            self.gaps = 0             # frames missing from seq (dropped before they reached us)
            self.server_dropped = 0   # the server's count of frames it dropped for us
            self._last_seq: int | None = None
            self._arrivals: deque[float] = deque(maxlen=600)
            self.t_s = 0.0
            self.detector_failures = 0            # profiles whose target detection raised
            self.detector_error: str | None = None  # the last such failure

    @property
    def mapper(self) -> Any:
        return self.slam_map.mapper if self.slam_map is not None else self._mapper

    @property
    def map_version(self) -> int:
        return self.slam_map.version if self.slam_map is not None else self._map_version

    def set_config(self, config: SensorConfig, revision: int, t_s: float | None = None) -> None:
        with self.lock:
            changed = revision != self.revision or config.to_dict() != self.config.to_dict()
            self.config = config
            self.revision = int(revision)
            self.configs[self.revision] = config
            for old in sorted(self.configs)[:-RECENT_REVISIONS]:
                del self.configs[old]
            if changed:
                self.config_version += 1
                self._last_seq = None
                t = self.t_s if t_s is None else t_s
                if self.recorder is not None:
                    self.recorder.write_config(config, revision, t)
                if self.viewer is not None:
                    self.viewer.write_config(config, revision, t)

    # -- input (source threads) ----------------------------------------------
    def ingest(self, rec: Measurement | LaserScan, *, dropped_total: int | None = None, quiet: bool = False,
               odometry: Pose2D | None = None) -> None:
        """One record from the source. `quiet` (replay seeks) feeds the map and
        the trajectory but not the waterfall, recorder or viewers. `odometry`:
        the robot's odometry pose at a measurement (--poses slam)."""
        with self.lock:
            if isinstance(rec, LaserScan):
                self.laser_scans += 1
                r = np.asarray(rec.ranges_m, dtype=np.float64)
                a = rec.robot.theta_rad + rec.mount_yaw_rad + rec.angle_min_rad + rec.angle_increment_rad * np.arange(r.size)
                ok = np.isfinite(r) & (r > 0) & (r < rec.max_range_m)
                self.laser_xy = np.stack([rec.robot.x_m + r[ok] * np.cos(a[ok]), rec.robot.y_m + r[ok] * np.sin(a[ok])], 1)
                self.laser_version += 1
            elif isinstance(rec, Measurement):
                self.frames += 1
                self.t_s = rec.t_s
                if self._last_seq is not None and rec.seq > self._last_seq + 1:
                    self.gaps += rec.seq - self._last_seq - 1
                self._last_seq = rec.seq
                if dropped_total is not None:
                    self.server_dropped = int(dropped_total)
                self._arrivals.append(time.monotonic())
                shown = rec
                if self.slam_map is not None:
                    # The path shown is the SLAM's estimate (_trajectory_xy), not a list kept here.
                    self.slam_map.add(rec, odometry)
                    now = self.slam_map.pose_now()
                    if now is not None:
                        shown = replace(rec, robot=Pose2D(*map(float, now)))
                else:
                    self._mapper.integrate(rec)
                    self._map_version += 1
                    p = rec.robot
                    if math.isfinite(p.x_m) and math.isfinite(p.y_m) and len(self.trajectory) < MAX_TRAJECTORY:
                        last = self.trajectory[-1] if self.trajectory else None
                        if last is None or math.hypot(p.x_m - last[0], p.y_m - last[1]) >= 0.02:
                            self.trajectory.append((p.x_m, p.y_m))
                self.latest = shown
                if not quiet:
                    db = amplitude_db(rec.profile)
                    self.latest_db = db
                    q = np.clip((db - DB_FLOOR) * (255.0 / (DB_CEIL - DB_FLOOR)), 0, 255).astype(np.uint8)
                    self.row_seq += 1
                    self.ring.append((self.row_seq, q))
            else:
                return
            if not quiet:
                if self.recorder is not None:
                    self.recorder.write(rec)
                if self.viewer is not None:
                    self.viewer.write(rec)

    # -- output (web side) ---------------------------------------------------
    def rate_hz(self) -> float:
        with self.lock:
            now = time.monotonic()
            recent = [t for t in self._arrivals if now - t <= 2.0]
            if len(recent) < 2:
                return 0.0
            return (len(recent) - 1) / max(recent[-1] - recent[0], 1e-6) if now - recent[-1] < 1.0 else 0.0

    def tick(self, cursor: int) -> tuple[int, dict[str, Any] | None]:
        """(new cursor, message) with every waterfall row after `cursor` and the
        latest profile; None when nothing new arrived."""
        with self.lock:
            if self.latest is None or self.row_seq <= cursor:
                return cursor, None
            rows = [q for s, q in self.ring if s > cursor]
            skipped = max(0, self.row_seq - cursor - len(rows)) if cursor else 0
            m = self.latest
            db = self.latest_db if self.latest_db is not None else amplitude_db(m.profile)
            cfg = self.config
            cursor = self.row_seq
        rng = np.asarray(m.range_m, dtype=np.float64)
        bin_m = float(rng[1] - rng[0]) if rng.size > 1 else cfg.range_bin_m
        det_ranges, det_db, threshold_db = self._detect(m, cfg, bin_m)
        if rows:
            width = len(rows[-1])
            rows = [r for r in rows if len(r) == width]
            block = np.stack(rows) if rows else np.zeros((0, 0), np.uint8)
        else:
            block = np.zeros((0, 0), np.uint8)
        msg = {
            "type": "frames",
            "seq": m.seq,
            "t_s": m.t_s,
            "revision": m.config_revision,
            "range_start_m": float(rng[0]) if rng.size else 0.0,
            "range_bin_m": bin_m,
            "profile_db": [round(float(v), 2) for v in db],
            "threshold_db": threshold_db,
            "detections": [{"range_m": r, "db": a} for r, a in zip(det_ranges, det_db)],
            "rows": base64.b64encode(block.tobytes()).decode("ascii"),
            "n_rows": int(block.shape[0]),
            "row_bins": int(block.shape[1]) if block.ndim == 2 else 0,
            "rows_skipped": skipped,
            "db_floor": DB_FLOOR,
            "db_ceil": DB_CEIL,
            "pose": {"x_m": m.robot.x_m, "y_m": m.robot.y_m, "theta_rad": m.robot.theta_rad},
            "sensor_xy_m": list(m.sensor_xy_m),
            "bearing_rad": m.bearing_rad,
            "beamwidth_rad": m.beamwidth_rad,
            "max_range_m": float(rng[-1]) if rng.size else 0.0,
        }
        return cursor, msg

    def _detect(self, m: Measurement, cfg: SensorConfig, bin_m: float) -> tuple[list, list, list]:
        """Targets of the latest profile for the live view: (ranges m, amplitudes dB,
        threshold dB per bin). A failure is counted and reported in the status
        message (and logged once), and the view goes on without targets."""
        try:
            from radarmap import processing as P

            same = len(m.profile) == cfg.n_bins
            d = P.detect(m.profile, cfg if same else None, range_bin_m=None if same else bin_m, **DETECTOR)
            thr = np.asarray(d.threshold, dtype=np.float64)
            with np.errstate(divide="ignore", invalid="ignore"):
                tdb = 20.0 * np.log10(thr)
            return ([float(x) for x in d.range_m], [float(x) for x in amplitude_db(d.amplitude)],
                    [_finite(round(v, 2)) for v in tdb])
        except Exception as exc:  # a detector failure must not stop the live view
            with self.lock:
                self.detector_failures += 1
                first = self.detector_error is None
                self.detector_error = f"{type(exc).__name__}: {exc}"
            if first:
                log.warning("gui: target detection failed (%s); the view goes on without targets", exc)
            return [], [], []

    def status(self) -> dict[str, Any]:
        with self.lock:
            st = self.mapper.stats
            return {
                "type": "status",
                "rate_hz": round(self.rate_hz(), 1),
                "frames": self.frames,
                "laser_scans": self.laser_scans,
                "drops": self.gaps,
                "server_dropped": self.server_dropped,
                "revision": self.revision,
                "t_s": self.t_s,
                "integrated": st.get("integrated", 0),
                "poses": "slam" if self.slam_map is not None else "source",
                "slam": self.slam_map.summary() if self.slam_map is not None else None,
                "recording": self.recorder.info() if self.recorder is not None else None,
                "source": dict(self.source_info),
                "server": dict(self.server_status),
                "error": self.error,
                "detector_failures": self.detector_failures,
                "detector_error": self.detector_error,
            }

    def config_message(self) -> dict[str, Any]:
        with self.lock:
            return {"type": "config", "config": self.config.to_dict(), "revision": self.revision,
                    "derived": derived(self.config), "version": self.config_version}

    def overlay_message(self, laser_version: int) -> tuple[int, dict | None]:
        """Trajectory (and the laser scan when it changed since `laser_version`)."""
        with self.lock:
            traj = self._trajectory_xy()
            msg: dict[str, Any] = {"type": "overlay", "trajectory": np.round(traj[-4000:], 3).tolist()}
            if self.laser_xy is not None and self.laser_version != laser_version:
                msg["laser"] = np.round(self.laser_xy, 3).tolist()
            return self.laser_version, msg

    def _trajectory_xy(self) -> np.ndarray:
        """(n, 2) the robot's path as shown: the SLAM's estimate with --poses slam (thinned to 2 cm steps)."""
        if self.slam_map is None:
            return np.asarray(self.trajectory, dtype=np.float64).reshape(-1, 2)
        xy = self.slam_map.trajectory_xy()
        if len(xy) < 2:
            return xy
        step = np.floor(np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]) / 0.02)
        keep = np.concatenate([[True], step[1:] != step[:-1]])
        keep[-1] = True
        return xy[keep]

    def slam_rows(self) -> np.ndarray | None:
        """--poses slam: the estimated trajectory so far, (n, 4) t, x, y, θ (None otherwise)."""
        with self.lock:
            if self.slam_map is None or self.slam_map.slam is None:
                return None
            return self.slam_map.slam.rows()

    def map_data(self, overlays: bool = True):
        """The map to save: the live mapper's — with arc-carving's default, its
        two-pass map of every measurement so far. Both passes run here, under
        the lock: seconds for an hour's stream."""
        with self.lock:
            traj = self._trajectory_xy() if overlays else np.zeros((0, 2))
            ov = {"trajectory_xy_m": traj} if len(traj) else {}
            if overlays and self.laser_xy is not None and len(self.laser_xy):
                ov["laser_xy_m"] = self.laser_xy
            return self.mapper.map(overlays=ov) if self.mapper.stats.get("integrated", 0) else None

    def map_stamp(self) -> tuple[int, int]:
        """Changes when `map_image` has something new to show: a measurement
        mapped, or a two-pass run finished (which may come after the stream stops).
        Without the state lock (as `map_version`): the web loop asks it between renders."""
        return self.map_version, self._two_pass.stamp()

    def wait_for_two_pass_map(self, timeout_s: float | None = None) -> None:
        """Until the two-pass map run under way (if any) is done (tests, scripts)."""
        with self.lock:
            view = self._two_pass
        view.wait(timeout_s)

    def map_image(self) -> dict[str, Any] | None:
        """{"png": base64, "extent_m": [x0, x1, y0, y1], "version", "form"} of the
        map, downsampled to MAP_MAX_PIXELS (cached per map version). With
        arc-carving's default the latest two-pass map of the stream (`form`
        "two-pass", gui/two_pass.py: its version is the one it was forked at; a
        newer run is started here), and its first pass as the looks came
        ("first-pass") until the first run is done; else the live map ("live")."""
        read, shown = None, None
        with self.lock:
            version = self.map_version
            integrated = self.mapper.stats.get("integrated", 0)
            if self._live_two_pass and integrated:
                self._two_pass.request(self.mapper, version)
            latest = self._two_pass.latest()
            if latest is not None:
                out, m = latest
                shown, self._two_pass_shown = self._two_pass_shown, out["version"]
            elif self._map_cache is not None and self._map_cache[0] == version:
                return self._map_cache[1]
            elif integrated:
                # Copy the mapper's state under the lock; read it into a map after.
                read = self.mapper.map_deferred(preview=self._live_two_pass)
        if latest is not None:
            if shown != out["version"] and self.viewer is not None:
                self.viewer.map(m)
            return out
        m = read() if read is not None else None
        if m is None or not all(m.shape):
            return None
        out = render_map_image(m, version, "first-pass" if self._live_two_pass else "live")
        with self.lock:
            self._map_cache = (version, out)
        if self.viewer is not None:
            self.viewer.map(m)
        return out


def render_map_image(m: Any, version: int, form: str) -> dict[str, Any]:
    """A MapData as the page's map message: a PNG downsampled to MAP_MAX_PIXELS."""
    from PIL import Image

    from radarmap.sinks.mappng import occupancy_rgb

    rgb = np.round(occupancy_rgb(m) * 255).astype(np.uint8)[::-1]  # top row = largest y
    img = Image.fromarray(rgb, "RGB")
    h, w = m.shape
    scale = min(1.0, MAP_MAX_PIXELS / max(h, w))
    if scale < 1.0:
        img = img.resize((max(1, round(w * scale)), max(1, round(h * scale))), Image.Resampling.BOX)
    buf = io.BytesIO()
    img.save(buf, "PNG", optimize=False, compress_level=3)
    x0, x1, y0, y1 = m.extent_m()
    return {"type": "map", "png": base64.b64encode(buf.getvalue()).decode("ascii"), "extent_m": [x0, x1, y0, y1],
            "shape": [h, w], "resolution_m": m.resolution_m, "version": version, "form": form,
            "known_cells": int(np.count_nonzero(m.known))}


__all__ = ["GuiState", "derived", "amplitude_db", "DB_FLOOR", "DB_CEIL"]
