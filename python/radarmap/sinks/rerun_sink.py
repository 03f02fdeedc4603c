"""Logging a radarmap session to Rerun (the optional `rerun-sdk` package).

    sink = RerunSink(save="run.rrd")        # or spawn=True: start a native viewer
    for rec in records: sink.write(rec)
    sink.map(mapdata)
    sink.close()

Entities (timeline `t`, seconds of the run clock, as `t_s`):
- `world/robot`         Transform3D: the robot pose (x, y, θ) in the world
- `world/trajectory`    LineStrips3D: the path so far (refreshed with the map)
- `world/radar/beam`    LineStrips3D: the beam sector (±beamwidth/2) to the strongest return
- `world/laser`         Points3D: laser returns in the world frame
- `world/map`           GridMap (RGBA, the map PNG's colours) at the map's origin
- `radar/profile`       BarChart: the range profile in dB (bin i at i·range_bin_m)
- `radar/peak_range_m`  Scalars: range of the strongest bin
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData
from radarmap.measurement import LaserScan, Measurement

TIMELINE = "t"
ENTITIES = (
    "world/robot",
    "world/trajectory",
    "world/radar/beam",
    "world/laser",
    "world/map",
    "radar/profile",
    "radar/peak_range_m",
)
MAX_TRAJECTORY_POINTS = 20000


def _require_rerun():
    try:
        import rerun as rr
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("--rerun: the rerun-sdk package is not installed (pip install 'radarmap[viewers]')") from None
    return rr


def amplitude_db(profile: np.ndarray) -> np.ndarray:
    """20·log10 of linear amplitudes, floored at -40 dB (float32)."""
    a = np.asarray(profile, dtype=np.float32)
    return (20.0 * np.log10(np.maximum(a, 0.01))).astype(np.float32)


class RerunSink:
    """A Rerun recording stream writing to `save` (an .rrd file) and/or a
    spawned native viewer (`spawn=True`) or a running one (`connect` URL)."""

    def __init__(
        self,
        save: str | Path | None = None,
        *,
        spawn: bool = False,
        connect: str | None = None,
        application_id: str = "radarmap",
        profile_every: int = 1,
    ) -> None:
        rr = _require_rerun()
        self._rr = rr
        self.rec = rr.RecordingStream(application_id)
        self.save_path = Path(save) if save is not None else None
        sinks = []
        if self.save_path is not None:
            self.save_path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.save_path)))
        if connect:
            sinks.append(rr.GrpcSink(connect))
        if sinks:
            self.rec.set_sinks(*sinks)
        if spawn:
            try:
                self.rec.spawn(connect=True)
            except Exception as exc:  # no viewer binary or no display
                raise InputError(f"--rerun: cannot start the Rerun viewer ({exc}); use --rerun-save FILE") from None
        self.profile_every = max(1, int(profile_every))
        self._n = 0
        self._trajectory: list[tuple[float, float, float]] = []
        self.closed = False
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _time(self, t_s: float) -> None:
        self.rec.set_time(TIMELINE, duration=float(t_s))

    def write(self, record) -> None:
        if self.closed:
            return
        rr = self._rr
        if isinstance(record, Measurement):
            self._time(record.t_s)
            p = record.robot
            self.rec.log(
                "world/robot",
                rr.Transform3D(
                    translation=[p.x_m, p.y_m, 0.0],
                    rotation_axis_angle=rr.RotationAxisAngle(axis=[0, 0, 1], radians=p.theta_rad),
                ),
            )
            if len(self._trajectory) < MAX_TRAJECTORY_POINTS and math.isfinite(p.x_m) and math.isfinite(p.y_m):
                self._trajectory.append((p.x_m, p.y_m, 0.0))
            self._n += 1
            if self._n % self.profile_every:
                return
            prof = np.asarray(record.profile)
            if prof.size:
                db = amplitude_db(prof)
                self.rec.log("radar/profile", rr.BarChart(db))
                i = int(np.argmax(prof))
                rng = float(np.asarray(record.range_m)[i])
                self.rec.log("radar/peak_range_m", rr.Scalars(rng))
                sx, sy = record.sensor_xy_m
                b, w = record.bearing_rad, record.beamwidth_rad
                angles = np.linspace(b - w / 2, b + w / 2, 9)
                arc = [[sx + rng * math.cos(a), sy + rng * math.sin(a), record.mount.z_m] for a in angles]
                pts = [[sx, sy, record.mount.z_m], *arc, [sx, sy, record.mount.z_m]]
                self.rec.log("world/radar/beam", rr.LineStrips3D([pts], colors=[[60, 130, 255]]))
        elif isinstance(record, LaserScan):
            self._time(record.t_s)
            r = np.asarray(record.ranges_m, dtype=np.float64)
            a = (
                record.robot.theta_rad
                + record.mount_yaw_rad
                + record.angle_min_rad
                + record.angle_increment_rad * np.arange(r.size)
            )
            ok = np.isfinite(r) & (r > 0) & (r < record.max_range_m)
            pts = np.stack(
                [record.robot.x_m + r[ok] * np.cos(a[ok]), record.robot.y_m + r[ok] * np.sin(a[ok]), np.zeros(ok.sum())],
                axis=1,
            )
            self.rec.log("world/laser", rr.Points3D(pts, colors=[[0, 190, 230]], radii=0.03))

    def map(self, m: MapData, t_s: float | None = None) -> None:
        """The map as a GridMap (RGBA in the map PNG's colours; row 0 = smallest y)
        and the trajectory so far."""
        if self.closed:
            return
        from radarmap.sinks.mappng import occupancy_rgb

        rr = self._rr
        if t_s is not None:
            self._time(t_s)
        h, w = m.shape
        if h and w:
            rgba = np.empty((h, w, 4), dtype=np.uint8)
            rgba[..., :3] = np.round(occupancy_rgb(m) * 255).astype(np.uint8)
            rgba[..., 3] = 255
            self.rec.log(
                "world/map",
                rr.GridMap(
                    data=np.ascontiguousarray(rgba).tobytes(),
                    format=rr.components.ImageFormat(width=w, height=h, color_model="RGBA", channel_datatype="U8"),
                    cell_size=float(m.resolution_m),
                    translation=[float(m.origin_xy_m[0]), float(m.origin_xy_m[1]), -0.01],
                ),
            )
        if len(self._trajectory) > 1:
            self.rec.log("world/trajectory", rr.LineStrips3D([self._trajectory], colors=[[25, 75, 230]]))

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.rec.flush()
        try:
            self.rec.disconnect()
        except Exception:  # pragma: no cover
            pass


def rrd_entities(path: str | Path) -> dict[str, int]:
    """Entity path -> number of rows logged, read back from an .rrd file."""
    rr = _require_rerun()
    from rerun.chunk import RrdReader  # noqa: F401  (rr imported first for the error message)

    counts: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream():
        e = str(chunk.entity_path)
        counts[e] = counts.get(e, 0) + int(chunk.num_rows)
    del rr
    return counts


def _last_row(path: str | Path, entity: str, column: str):
    from rerun.chunk import RrdReader

    last = None
    for chunk in RrdReader(str(path)).stream():
        if str(chunk.entity_path) == entity:
            rb = chunk.to_record_batch()
            if column in rb.schema.names and rb.num_rows:
                last = rb.column(column)[rb.num_rows - 1].as_py()
    return last


def render_rrd_png(path: str | Path, png: str | Path, title: str = "") -> Path:
    """A picture of what an .rrd holds, drawn with matplotlib from the data read
    back with the Rerun SDK: the last `world/map` GridMap, `world/trajectory`
    and `world/laser`. (Not a screenshot of the Rerun viewer, which needs a
    display; the docs say so.)"""
    _require_rerun()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    data = _last_row(path, "/world/map", "GridMap:data")
    fmt = _last_row(path, "/world/map", "GridMap:format")
    cell = _last_row(path, "/world/map", "GridMap:cell_size")
    origin = _last_row(path, "/world/map", "GridMap:translation")
    if data is None or fmt is None:
        raise InputError(f"{path}: no world/map GridMap in the recording")
    fmt = fmt[0] if isinstance(fmt, list) else fmt
    data = data[0] if isinstance(data, list) and data and isinstance(data[0], (list, bytes)) else data
    cell = float(cell[0] if isinstance(cell, list) else cell)
    origin = origin[0] if isinstance(origin, list) and origin and isinstance(origin[0], list) else origin
    w, h = int(fmt["width"]), int(fmt["height"])
    rgba = np.frombuffer(bytes(bytearray(data)), dtype=np.uint8).reshape(h, w, 4)
    x0, y0 = float(origin[0]), float(origin[1])
    fig = Figure(figsize=(7, 7 * h / max(w, 1) + 0.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(rgba, origin="lower", extent=(x0, x0 + w * cell, y0, y0 + h * cell), interpolation="nearest")
    traj = _last_row(path, "/world/trajectory", "LineStrips3D:strips")
    if traj:
        t = np.asarray(traj[0], dtype=float)
        ax.plot(t[:, 0], t[:, 1], "-", color=(0.1, 0.3, 0.9), lw=1.2, label="world/trajectory")
    laser = _last_row(path, "/world/laser", "Points3D:positions")
    if laser:
        p = np.asarray(laser, dtype=float)
        ax.plot(p[:, 0], p[:, 1], ".", ms=2, color=(0.0, 0.75, 0.9), label="world/laser (last scan)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(title or f"{Path(path).name}: world/map (GridMap) read back from the .rrd", fontsize=9)
    if traj or laser:
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    return png


__all__ = ["RerunSink", "ENTITIES", "TIMELINE", "rrd_entities", "amplitude_db", "render_rrd_png"]
