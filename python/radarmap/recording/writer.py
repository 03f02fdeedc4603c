"""`McapRecorder`: writes a radarmap run as an MCAP log (protobuf messages).

Crash safety: the log is written under its final name, in chunks of
`chunk_size` bytes (uncompressed) straight to the kernel (no user-space
buffer), so a killed writer leaves every finished chunk on disk and loses only
the chunk it was filling. Such a summary-less log is readable by
`radarmap.sources.mcap.McapSource`. See docs/logs.md.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Iterable

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from mcap.writer import CompressionType
from mcap_protobuf.writer import Writer

import radarmap
from radarmap._core import SensorConfig
from radarmap.errors import InputError
from radarmap.measurement import LaserScan, Measurement, OdometryPose, Pose2D
from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb
from radarmap.recording import convert as cv
from radarmap.recording import topics as T
from radarmap.recording.run_info import RunInfo

# 128 KiB uncompressed ≈ 80 measurements with raw IF: about 1.6 s at 50 Hz is
# the most a crash can lose.
DEFAULT_CHUNK_SIZE = 128 * 1024


class _UnbufferedFile:
    """Minimal file object for the MCAP writer: each write goes to the kernel
    whole and at once, so what the writer finished survives a SIGKILL."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
        self._pos += len(data)
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self._fd >= 0:
            os.fsync(self._fd)
            os.close(self._fd)
            self._fd = -1


def run_info_to_proto(info: RunInfo) -> pb.RunInfo:
    return pb.RunInfo(
        source=info.source,
        scene_name=info.scene_name,
        seed=int(info.seed),
        scene_yaml=info.scene_yaml,
        config=cv.config_to_proto(info.config),
        radarmap_version=info.radarmap_version or radarmap.__version__,
    )


def _uniform_axis(range_m: np.ndarray, config: SensorConfig) -> tuple[float, float]:
    """(range_start_m, range_bin_m) of an evenly spaced axis; the records store
    only these two numbers (readers rebuild a float32 axis), so an uneven axis
    cannot be logged faithfully. The configuration's exact bin is preferred."""
    r = np.asarray(range_m, dtype=np.float64)
    if r.size == 0:
        return 0.0, 0.0
    if r.size == config.n_bins and np.allclose(r, config.range_axis_m(), rtol=1e-6, atol=1e-6):
        return 0.0, config.range_bin_m
    start = float(r[0])
    step = float(r[-1] - r[0]) / (r.size - 1) if r.size > 1 else 0.0
    if not np.allclose(start + np.arange(r.size) * step, r, rtol=1e-6, atol=1e-6):
        raise InputError("range_m: not evenly spaced (expected start + i·range_bin_m for the log)")
    return start, step


class McapRecorder:
    """Context manager writing Measurement / LaserScan records to `path`.

    Topics (radarmap.recording.topics): /radar/config, /radar/run_info,
    /radar/raw, /radar/profile, /robot/pose (+ /robot/pose_2d), /robot/pose_odom
    when odometry is written, /tf, /laser/scan (+ /laser/scan_params). Records
    must be written in time order.
    """

    def __init__(
        self,
        path: str | Path,
        run_info: RunInfo | None = None,
        *,
        write_raw: bool = True,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
    ) -> None:
        self.path = Path(path)
        self.run_info = run_info or RunInfo()
        self.write_raw = write_raw
        self._chunk_size = chunk_size
        try:
            self._compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[
                compression
            ]
        except KeyError:
            raise InputError(f"compression: '{compression}' is invalid (expected zstd, lz4 or none)") from None
        self._file: _UnbufferedFile | None = None
        self._writer: Writer | None = None
        self._config_revisions: set[int] = set()  # the revisions the log holds a configuration for
        self._last_pose: tuple | None = None
        self.counts: dict[str, int] = {}

    # -- lifecycle -----------------------------------------------------------
    def open(self) -> "McapRecorder":
        self._file = _UnbufferedFile(self.path)
        self._writer = Writer(self._file, chunk_size=self._chunk_size, compression=self._compression)
        info = run_info_to_proto(self.run_info)
        # The metadata record sits outside chunks: on disk immediately.
        self._writer.add_metadata(
            T.METADATA_RUN_INFO,
            {
                "source": info.source,
                "scene_name": info.scene_name,
                "seed": str(info.seed),
                "radarmap_version": info.radarmap_version,
                "config": json.dumps(self.run_info.config.to_dict(), sort_keys=True),
            },
        )
        self._put(T.RUN_INFO, info, 0.0)
        self._write_config(self.run_info.config, revision=0, t_s=0.0)
        return self

    def close(self) -> None:
        """Writes the summary and footer; the log is then complete."""
        if self._writer is not None:
            self._writer.finish()
            self._writer = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> "McapRecorder":
        return self.open()

    def __exit__(self, *exc) -> None:
        # On an exception the log is still finished (valid, partial); callers
        # that must not leave it (e.g. `radarmap simulate`) delete it.
        self.close()

    # -- records -------------------------------------------------------------
    def _put(self, topic: str, msg, t_s: float) -> None:
        if self._writer is None:
            raise RuntimeError("McapRecorder is not open (use it as a context manager)")
        ns = cv.time_ns(t_s)
        self._writer.write_message(topic, msg, log_time=ns, publish_time=ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _write_config(self, config: SensorConfig, revision: int, t_s: float) -> None:
        self._put(T.CONFIG, cv.config_to_proto(config, revision), t_s)
        self._config_revisions.add(int(revision))

    def write_config(self, config: SensorConfig, revision: int, t_s: float) -> None:
        """Publishes a new configuration revision (frames then cite it)."""
        self._write_config(config, revision, t_s)

    def write(self, item: Measurement | LaserScan | OdometryPose) -> None:
        if isinstance(item, Measurement):
            self.write_measurement(item)
        elif isinstance(item, LaserScan):
            self.write_laser_scan(item)
        elif isinstance(item, OdometryPose):
            self.write_pose(item.t_s, item.pose, odometry=True)
        else:
            raise InputError(f"record: {type(item).__name__} is invalid (expected Measurement, LaserScan or OdometryPose)")

    def write_pose(self, t_s: float, pose: Pose2D, *, odometry: bool = False) -> None:
        """Robot pose at t_s: exact planar copy plus the Foxglove pose and the
        world->robot transform. Repeats of the last pose are skipped."""
        if odometry:
            self._put(T.POSE_ODOM_2D, cv.robot_pose(t_s, pose, ground_truth=False), t_s)
            self._put(T.POSE_ODOM, cv.pose_in_frame(t_s, pose), t_s)
            return
        key = (t_s, pose)
        if key == self._last_pose:
            return
        self._last_pose = key
        self._put(T.POSE_2D, cv.robot_pose(t_s, pose, ground_truth=True), t_s)
        self._put(T.POSE, cv.pose_in_frame(t_s, pose), t_s)

    def write_measurement(self, m: Measurement) -> None:
        if self._config_revisions and m.config_revision not in self._config_revisions:
            # A revision we were never told about: keep citing it, but say what we know.
            self._write_config(self.run_info.config, m.config_revision, m.t_s)
        self.write_pose(m.t_s, m.robot)
        self._put(
            T.TF,
            FrameTransforms(
                transforms=[
                    cv.transform(m.t_s, T.WORLD_FRAME, T.ROBOT_FRAME, m.robot.x_m, m.robot.y_m, 0.0, m.robot.theta_rad),
                    cv.transform(
                        m.t_s, T.ROBOT_FRAME, T.RADAR_FRAME, m.mount.x_m, m.mount.y_m, m.mount.z_m, m.mount.yaw_rad + m.pan_rad
                    ),
                ]
            ),
            m.t_s,
        )
        header = pb.FrameHeader(
            seq=m.seq,
            t_s=m.t_s,
            config_revision=m.config_revision,
            pan_rad=m.pan_rad,
            beamwidth_rad=m.beamwidth_rad,
            mount=cv.mount_to_proto(m.mount),
        )
        if self.write_raw and m.raw_if is not None:
            raw = np.ascontiguousarray(m.raw_if, dtype="<i2")
            self._put(
                T.RAW,
                pb.RawFrame(
                    header=header,
                    samples_le_i16=raw.tobytes(),
                    n_samples=raw.size,
                    sample_rate_hz=self.run_info.config.sample_rate_hz,
                ),
                m.t_s,
            )
        prof = np.ascontiguousarray(m.profile, dtype="<f4")
        start, step = _uniform_axis(m.range_m, self.run_info.config)
        self._put(
            T.PROFILE,
            pb.RangeProfile(
                header=header, amplitude_le_f32=prof.tobytes(), n_bins=prof.size, range_start_m=start, range_bin_m=step
            ),
            m.t_s,
        )

    def write_laser_scan(self, s: LaserScan) -> None:
        ranges = np.asarray(s.ranges_m, dtype=np.float64)
        self._put(
            T.LASER_PARAMS,
            pb.LaserScanParams(
                angle_increment_rad=s.angle_increment_rad,
                max_range_m=s.max_range_m,
                mount_yaw_rad=s.mount_yaw_rad,
                n_beams=ranges.size,
                t_s=s.t_s,
            ),
            s.t_s,
        )
        self.write_pose(s.t_s, s.robot)
        self._put(
            T.TF,
            FrameTransforms(
                transforms=[
                    cv.transform(s.t_s, T.WORLD_FRAME, T.ROBOT_FRAME, s.robot.x_m, s.robot.y_m, 0.0, s.robot.theta_rad),
                    cv.transform(s.t_s, T.ROBOT_FRAME, T.LASER_FRAME, 0.0, 0.0, 0.0, s.mount_yaw_rad),
                ]
            ),
            s.t_s,
        )
        # Foxglove shows no beams beyond max range; inf stays inf (no return).
        self._put(T.LASER, cv.fox_laser_scan(s.t_s, ranges, s.angle_min_rad, s.angle_increment_rad), s.t_s)


def record_measurements(
    path: str | Path, items: Iterable[Measurement | LaserScan], run_info: RunInfo | None = None, **options
) -> dict[str, int]:
    """Writes every record of `items` to `path`; returns messages per topic."""
    with McapRecorder(path, run_info, **options) as rec:
        for item in items:
            rec.write(item)
    return dict(rec.counts)


__all__ = ["McapRecorder", "record_measurements", "DEFAULT_CHUNK_SIZE"]
