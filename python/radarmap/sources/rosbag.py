"""ROS bags through `rosbags`: ROS 1 `.bag`, ROS 2 bag directories (or a
`.db3`/`.mcap` file inside one).

Topics (options; defaults pick by message type, preferring the usual names):
- `scan_topic`   sensor_msgs/LaserScan → `LaserScan` records (default `/scan`)
- `radar_topic`  sensor_msgs/Image polar radar scan → one `Measurement` per row
  (default: an Image topic whose name contains "radar", e.g. `/radar/polar`)
- `odom_topic`   nav_msgs/Odometry → robot pose (default `/odom`)
- `/tf`, `/tf_static` tf2_msgs/TFMessage → robot pose as the chain
  `world_frame` → `base_frame` (defaults: the tree's root → "base_link"),
  preferred over odometry when the chain exists (`pose_source="auto"|"tf"|"odom"`).
Poses are interpolated linearly at each record's header stamp (clamped at the
ends); a record without any pose source gets the origin. `t_s` is the header
stamp (bag time when the stamp is 0) minus the bag's start time.

Polar radar images (the way Navtech drivers publish them): rows = azimuths,
columns = range bins. Accepted encodings: `mono8` (power = value/255),
`mono16` (value/65535, either endianness), `32FC1` (float power as is).
Parameters (options): `radar_range_resolution_m` (0.0438), bin i at
(i + 0.5)·resolution; `radar_azimuths` (default: image height) spread over
one full turn starting at `radar_azimuth_offset_rad` (0); `radar_clockwise`
(True: Navtech azimuths turn clockwise, so pan = −azimuth);
`radar_beamwidth_rad` (1.8°); `radar_scan_period_s` (0.25): row k is stamped
header + k·period/azimuths. `radar_layout="oxford"` instead decodes the
Oxford-style first 11 columns of every row (int64 µs stamp, uint16 encoder
angle of 5600 counts per turn, valid flag) and uses them for time and azimuth.
The radar sits at the base origin with mount yaw 0 unless tf has a transform
base_frame → the image's frame_id (or option `radar_mount`: a SensorMount).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from radarmap.errors import InputError, LogError
from radarmap.measurement import LaserScan, Measurement, Pose2D, SensorMount
from radarmap.sources.base import Source, Trajectory, has_suffix, read_head, register_source
from radarmap.sources.mcap import mcap_profile
from radarmap.sources.timebase import StampOrder

LASER_TYPE = "sensor_msgs/msg/LaserScan"
IMAGE_TYPE = "sensor_msgs/msg/Image"
ODOM_TYPE = "nav_msgs/msg/Odometry"
TF_TYPE = "tf2_msgs/msg/TFMessage"
ROS1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _stamp_ns(msg: Any, bag_ns: int) -> int:
    st = msg.header.stamp
    ns = int(st.sec) * 1_000_000_000 + int(st.nanosec)
    return ns if ns > 0 else bag_ns


class _PoseSeries:
    """Time-sorted 2D poses with linear interpolation (angles unwrapped)."""

    def __init__(self, t_ns: list[int], xyt: list[tuple[float, float, float]]) -> None:
        order = np.argsort(np.asarray(t_ns, dtype=np.int64), kind="stable")
        self.t_ns = np.asarray(t_ns, dtype=np.int64)[order]
        p = np.asarray(xyt, dtype=np.float64).reshape(-1, 3)[order]
        p[:, 2] = np.unwrap(p[:, 2])
        self.p = p

    def at(self, t_ns: int) -> np.ndarray:
        if len(self.t_ns) == 1:
            return self.p[0]
        t = float(t_ns - self.t_ns[0])
        tp = (self.t_ns - self.t_ns[0]).astype(np.float64)
        return np.array([np.interp(t, tp, self.p[:, k]) for k in range(3)])


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


class _TfTree:
    """Planar tf: each child frame's parent link as a pose series."""

    def __init__(self) -> None:
        self.samples: dict[tuple[str, str], tuple[list[int], list]] = {}
        self.series: dict[str, tuple[str, _PoseSeries]] = {}

    def add(self, parent: str, child: str, t_ns: int, xyt: tuple[float, float, float]) -> None:
        key = (parent.lstrip("/"), child.lstrip("/"))
        ts, ps = self.samples.setdefault(key, ([], []))
        ts.append(t_ns)
        ps.append(xyt)

    def build(self) -> None:
        for (parent, child), (ts, ps) in self.samples.items():
            if child not in self.series:  # a frame has one parent; the first one wins
                self.series[child] = (parent, _PoseSeries(ts, ps))

    def root_of(self, frame: str) -> str:
        seen = set()
        while frame in self.series and frame not in seen:
            seen.add(frame)
            frame = self.series[frame][0]
        return frame

    def lookup(self, target: str, frame: str, t_ns: int) -> np.ndarray | None:
        """Pose of `frame` in `target` at t, or None when not connected."""
        pose = np.zeros(3)
        seen = set()
        frame = frame.lstrip("/")
        target = target.lstrip("/")
        while frame != target:
            if frame not in self.series or frame in seen:
                return None
            seen.add(frame)
            parent, series = self.series[frame]
            pose = _compose(series.at(t_ns), pose)
            frame = parent
        return pose


def _bag_paths(path: Path) -> list[Path]:
    """What AnyReader wants: the .bag file, or the ROS 2 bag directory."""
    if path.is_dir():
        return [path]
    if path.suffix == ".bag":
        return [path]
    if (path.parent / "metadata.yaml").is_file():
        return [path.parent]
    raise InputError(f"{path}: a ROS 2 storage file needs its bag directory with metadata.yaml "
                     f"(not found in {path.parent})")


@register_source
class RosbagSource(Source):
    """LaserScan, Odometry, tf and polar radar Image topics from a ROS bag."""

    kind = "rosbag"
    extensions = (".bag", ".db3", ".mcap", "<ROS 2 bag directory>")

    @classmethod
    def can_open(cls, path: Path) -> bool:
        if path.is_dir():
            return (path / "metadata.yaml").is_file()
        if has_suffix(path, (".bag",)):
            return read_head(path, len(ROS1_MAGIC)) == ROS1_MAGIC
        if has_suffix(path, (".db3",)):
            return read_head(path, 16) == SQLITE_MAGIC
        if has_suffix(path, (".mcap",)):
            return mcap_profile(path) == "ros2"
        return False

    def __init__(self, path: str | Path, *, scan_topic: str | None = None,
                 radar_topic: str | None = None, odom_topic: str | None = None,
                 pose_source: str = "auto", world_frame: str | None = None,
                 base_frame: str = "base_link",
                 radar_range_resolution_m: float = 0.0438, radar_azimuths: int | None = None,
                 radar_azimuth_offset_rad: float = 0.0, radar_clockwise: bool = True,
                 radar_beamwidth_rad: float = math.radians(1.8),
                 radar_scan_period_s: float = 0.25, radar_layout: str = "plain",
                 radar_mount: SensorMount | None = None, ground_truth: bool = False,
                 **options: Any) -> None:
        super().__init__(path, **options)
        if pose_source not in ("auto", "tf", "odom"):
            raise InputError(f"pose_source {pose_source!r}: expected 'auto', 'tf' or 'odom'")
        if radar_layout not in ("plain", "oxford"):
            raise InputError(f"radar_layout {radar_layout!r}: expected 'plain' or 'oxford'")
        self.radar = dict(range_resolution_m=float(radar_range_resolution_m),
                          azimuths=radar_azimuths, azimuth_offset_rad=float(radar_azimuth_offset_rad),
                          clockwise=bool(radar_clockwise), beamwidth_rad=float(radar_beamwidth_rad),
                          scan_period_s=float(radar_scan_period_s), layout=radar_layout)
        self.radar_mount = radar_mount
        self.base_frame = base_frame.lstrip("/")
        self.ground_truth = ground_truth
        self._paths = _bag_paths(self.path)
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        self._reader_args = dict(default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        try:
            with AnyReader(self._paths, **self._reader_args) as reader:
                topics = {name: info.msgtype for name, info in reader.topics.items()}
                counts = {name: info.msgcount for name, info in reader.topics.items()}
                self.start_ns = int(reader.start_time)
                self.scan_topic = self._pick(topics, scan_topic, LASER_TYPE, "/scan", "scan_topic")
                self.radar_topic = self._pick(topics, radar_topic, IMAGE_TYPE, "radar", "radar_topic")
                self.odom_topic = self._pick(topics, odom_topic, ODOM_TYPE, "/odom", "odom_topic")
                self.tf_topics = [t for t, ty in topics.items() if ty == TF_TYPE]
                self._read_poses(reader)
        except LogError:
            raise
        except Exception as exc:  # rosbags raises several unrelated error types
            raise LogError(f"{self.path}: cannot read ROS bag ({type(exc).__name__}: {exc})") from None
        self.world_frame = (world_frame or self._tf.root_of(self.base_frame)).lstrip("/")
        has_tf = self._tf.lookup(self.world_frame, self.base_frame, self.start_ns) is not None \
            and self.world_frame != self.base_frame
        if pose_source == "tf" and not has_tf:
            raise LogError(f"{self.path}: tf has no chain {self.world_frame} → {self.base_frame}")
        if pose_source == "odom" and self._odom is None:
            raise LogError(f"{self.path}: no nav_msgs/Odometry topic for pose_source='odom'")
        self.pose_source = ("tf" if has_tf else "odom" if self._odom is not None else "none") \
            if pose_source == "auto" else pose_source
        n_records = (counts.get(self.scan_topic, 0) if self.scan_topic else 0)
        self.metadata.update(
            kind=self.kind, frame=self.world_frame if self.pose_source == "tf" else "odom",
            topics=topics, scan_topic=self.scan_topic, radar_topic=self.radar_topic,
            odom_topic=self.odom_topic, tf_topics=self.tf_topics, pose_source=self.pose_source,
            n_scans=n_records, n_radar_images=counts.get(self.radar_topic, 0) if self.radar_topic else 0,
            n_records=n_records, radar=self.radar, start_ns=self.start_ns,
        )

    @staticmethod
    def _pick(topics: dict[str, str], wanted: str | None, msgtype: str, prefer: str,
              option: str) -> str | None:
        if wanted is not None:
            if wanted not in topics:
                raise InputError(f"{option} {wanted!r}: not in the bag; topics are {sorted(topics)}")
            if topics[wanted] != msgtype:
                raise InputError(f"{option} {wanted!r}: has type {topics[wanted]}, expected {msgtype}")
            return wanted
        of_type = sorted(t for t, ty in topics.items() if ty == msgtype)
        preferred = [t for t in of_type if prefer in t]
        if msgtype == IMAGE_TYPE:
            return preferred[0] if preferred else None  # only images that say "radar"
        return (preferred or of_type or [None])[0]

    def _read_poses(self, reader: Any) -> None:
        self._tf = _TfTree()
        odom_t, odom_p = [], []
        conns = [c for c in reader.connections if c.topic in self.tf_topics or c.topic == self.odom_topic]
        for conn, bag_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.msgtype == TF_TYPE:
                for tr in msg.transforms:
                    q, v = tr.transform.rotation, tr.transform.translation
                    self._tf.add(tr.header.frame_id, tr.child_frame_id, _stamp_ns(tr, bag_ns),
                                 (v.x, v.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)))
            else:
                q, v = msg.pose.pose.orientation, msg.pose.pose.position
                odom_t.append(_stamp_ns(msg, bag_ns))
                odom_p.append((v.x, v.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)))
        self._tf.build()
        self._odom = _PoseSeries(odom_t, odom_p) if odom_t else None

    def pose_at(self, t_ns: int, frame: str | None = None) -> Pose2D:
        """World pose of the base (or of `frame`, through tf) at t."""
        p = None
        if self.pose_source == "tf":
            p = self._tf.lookup(self.world_frame, (frame or self.base_frame), t_ns)
            if p is None and frame is not None:
                p = self._tf.lookup(self.world_frame, self.base_frame, t_ns)
        elif self.pose_source == "odom":
            p = self._odom.at(t_ns)
        if p is None:
            p = np.zeros(3)
        return Pose2D(float(p[0]), float(p[1]), float(math.remainder(p[2], 2 * math.pi)))

    def _mount_for(self, frame_id: str, t_ns: int) -> SensorMount:
        if self.radar_mount is not None:
            return self.radar_mount
        rel = self._tf.lookup(self.base_frame, frame_id, t_ns) if frame_id else None
        if rel is None:
            return SensorMount(0.0, 0.0, 0.0, 0.0)
        return SensorMount(float(rel[0]), float(rel[1]), 0.0, float(rel[2]))

    def measurements(self) -> Iterator[LaserScan | Measurement]:
        try:
            yield from self._records()
        except LogError:
            raise
        except Exception as exc:  # a bag damaged past its index
            raise LogError(f"{self.path}: cannot read ROS bag ({type(exc).__name__}: {exc})") from None

    def _records(self) -> Iterator[LaserScan | Measurement]:
        from rosbags.highlevel import AnyReader

        wanted = {t for t in (self.scan_topic, self.radar_topic) if t}
        seq = 0
        with AnyReader(self._paths, **self._reader_args) as reader:
            conns = [c for c in reader.connections if c.topic in wanted]
            orders = {c.topic: StampOrder(self.path, c.topic) for c in conns}
            for index, (conn, bag_ns, raw) in enumerate(reader.messages(connections=conns)):
                msg = reader.deserialize(raw, conn.msgtype)
                t_ns = _stamp_ns(msg, bag_ns)
                orders[conn.topic].add(t_ns, f"message #{index + 1} ({conn.topic}, header stamp {t_ns} ns)")
                if conn.msgtype == LASER_TYPE:
                    yield self._laser(msg, t_ns)
                else:
                    for m in self._radar_rows(msg, t_ns, seq, conn.topic, index):
                        seq += 1
                        yield m
            for order in orders.values():
                order.report(self.metadata)

    def _laser(self, msg: Any, t_ns: int) -> LaserScan:
        ranges = np.asarray(msg.ranges, dtype=np.float64)
        max_range = float(msg.range_max)
        # REP 117: inf = nothing within range, NaN = invalid; both are "no hit" here
        ranges = np.where(np.isfinite(ranges), ranges, max_range)
        laser_pose = self.pose_at(t_ns, frame=msg.header.frame_id or None)
        return LaserScan(
            t_s=(t_ns - self.start_ns) * 1e-9,
            robot=laser_pose,
            angle_min_rad=float(msg.angle_min),
            angle_increment_rad=float(msg.angle_increment),
            ranges_m=ranges,
            max_range_m=max_range,
            extra={"frame_id": msg.header.frame_id, "range_min_m": float(msg.range_min),
                   "base_pose": self.pose_at(t_ns)},
        )

    def _decode_image(self, msg: Any, topic: str, index: int) -> np.ndarray:
        h, w, step = int(msg.height), int(msg.width), int(msg.step)
        data = np.asarray(msg.data, dtype=np.uint8)
        enc = msg.encoding.lower()
        sizes = {"mono8": 1, "8uc1": 1, "mono16": 2, "16uc1": 2, "32fc1": 4}
        if enc not in sizes:
            raise LogError(f"{self.path}: {topic} message {index}: image encoding {msg.encoding!r}, "
                           f"expected mono8, mono16 or 32FC1")
        if data.size < h * step or step < w * sizes[enc]:
            raise LogError(f"{self.path}: {topic} message {index}: {data.size} data bytes for "
                           f"{h}×{w} step {step}, expected {h * step}")
        rows = data[: h * step].reshape(h, step)[:, : w * sizes[enc]]
        return rows  # raw bytes per row; _radar_rows views them by encoding

    def _radar_rows(self, msg: Any, t_ns: int, seq0: int, topic: str,
                    index: int) -> Iterator[Measurement]:
        rows = self._decode_image(msg, topic, index)
        enc = msg.encoding.lower()
        h = rows.shape[0]
        cfg = self.radar
        if cfg["layout"] == "oxford":
            if enc not in ("mono8", "8uc1") or rows.shape[1] <= 11:
                raise LogError(f"{self.path}: {topic} message {index}: oxford layout needs mono8 "
                               f"rows with more than 11 columns")
            row_t_ns = rows[:, 0:8].copy().view("<i8")[:, 0] * 1000
            azimuth = rows[:, 8:10].copy().view("<u2")[:, 0] * (2 * math.pi / 5600)
            valid = rows[:, 10] == 255
            power = rows[:, 11:].astype(np.float32) / np.float32(255)
        else:
            n_az = cfg["azimuths"] or h
            row_t_ns = t_ns + np.round(np.arange(h) * cfg["scan_period_s"] / h * 1e9).astype(np.int64)
            azimuth = cfg["azimuth_offset_rad"] + np.arange(h) * (2 * math.pi / n_az)
            valid = np.ones(h, dtype=bool)
            if enc in ("mono8", "8uc1"):
                power = rows.astype(np.float32) / np.float32(255)
            elif enc in ("mono16", "16uc1"):
                dt = ">u2" if msg.is_bigendian else "<u2"
                power = rows.copy().view(dt).astype(np.float32) / np.float32(65535)
            else:
                dt = ">f4" if msg.is_bigendian else "<f4"
                power = rows.copy().view(dt).astype(np.float32)
        n_bins = power.shape[1]
        range_m = ((np.arange(n_bins) + 0.5) * cfg["range_resolution_m"]).astype(np.float32)
        sign = -1.0 if cfg["clockwise"] else 1.0
        pan = np.angle(np.exp(1j * sign * azimuth))
        mount = self._mount_for(msg.header.frame_id, t_ns)
        seq = seq0
        for k in np.nonzero(valid)[0]:
            tk = int(row_t_ns[k])
            yield Measurement(
                seq=seq, t_s=(tk - self.start_ns) * 1e-9, robot=self.pose_at(tk), mount=mount,
                pan_rad=float(pan[k]), beamwidth_rad=cfg["beamwidth_rad"], range_m=range_m,
                profile=power[k],
            )
            seq += 1

    def trajectory(self) -> Trajectory | None:
        """The robot poses the source uses (tf chain or odometry samples)."""
        if self.pose_source == "odom":
            s = self._odom
        elif self.pose_source == "tf":
            s = self._tf.series.get(self.base_frame, (None, None))[1]
            t_ns = s.t_ns if s is not None else np.array([self.start_ns])
            poses = [self.pose_at(int(t)) for t in t_ns]
            p = np.array([(q.x_m, q.y_m, q.theta_rad) for q in poses]).reshape(-1, 3)
            return Trajectory((t_ns - self.start_ns) * 1e-9, p[:, 0], p[:, 1], p[:, 2])
        else:
            return None
        return Trajectory((s.t_ns - self.start_ns) * 1e-9, s.p[:, 0], s.p[:, 1], s.p[:, 2])

    def ground_truth_poses(self) -> Trajectory | None:
        """Bags do not say which poses are true; `ground_truth=True` vouches for them."""
        return self.trajectory() if self.ground_truth else None
