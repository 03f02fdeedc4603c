"""`McapSource`: reads a radarmap MCAP log back into Measurement / LaserScan.
It is the registry's reader for `.mcap` files; MCAP files with the "ros2"
profile are ROS 2 bags and go to the rosbag source instead.

The file is scanned record by record (not through the summary), so a log whose
writer was killed — no summary, no footer, ending after its last finished
chunk — reads like any other (`complete` is then False). A file cut off inside
a record (power lost during a drive, disk full) is read up to the last intact
record, as `mcap recover` does, with one warning naming the offset and the
record lost; `strict=True` (`radarmap map --strict`) refuses it instead. A CRC
failure or a malformed record raises one `LogError` naming the file, the record
and its byte offset. Files are recognised by their content (the MCAP magic),
so the `OUT.mcap.partial` of a killed recorder opens as it is.
"""

from __future__ import annotations

import io
import math
import struct
import warnings
import zlib
from bisect import bisect_left
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan as FoxLaserScan
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from google.protobuf.message import DecodeError
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, get_chunk_data_stream

from radarmap.errors import InputError, InputWarning, LogError
from radarmap.measurement import BeamRow, LaserScan, Measurement, Pose2D
from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb
from radarmap.recording import convert as cv
from radarmap.recording import topics as T
from radarmap.recording.run_info import RunInfo
from radarmap.sources.base import Source, Trajectory, read_head, register_source, slice_bounds
from radarmap.sources.mcap_parts import ChunkPlan, plan_part
from radarmap.sources.timebase import StampOrder

MAGIC = b"\x89MCAP0\r\n"
MCAP_MAGIC = MAGIC  # the name the rosbag source and tests use


def mcap_profile(path: Path) -> str | None:
    """The profile string of an MCAP file's header record, None if not MCAP."""
    head = read_head(path, 256)
    if not head.startswith(MCAP_MAGIC) or len(head) < 21 or head[8] != 0x01:
        return None
    (n,) = struct.unpack_from("<I", head, 17)
    return head[21 : 21 + n].decode("utf-8", errors="replace")


def _opname(op: int) -> str:
    try:
        return Opcode(op).name.title().replace("_", "")
    except ValueError:
        return f"opcode 0x{op:02x}"


class _Scan:
    """Everything the data section holds, in file order."""

    def __init__(self) -> None:
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.messages: list[tuple[int, int, str, bytes]] = []  # (log_time, order, topic, data)
        self.metadata: dict[str, dict[str, str]] = {}
        self.complete = False
        self.chunks = 0  # chunks read (with a chunk plan: the part's ones)
        self.message_chunk: list[int] = []  # a chunk plan's scan: by message order, the ordinal of its chunk
        self.end_offset = 0
        self.cut: str | None = None  # where a cut-off file ends, and what was lost there


def _cut_off(path: Path, out: _Scan, what: str, strict: bool) -> _Scan:
    """A file that ends inside a record: an error when strict, else everything before it, said once."""
    if strict:
        raise LogError(f"{path}: truncated: {what}")
    out.cut = what
    warnings.warn(f"{path}: cut off: {what}; the {len(out.messages)} messages before it "
                  f"({out.chunks} intact chunks) are used and that record is lost (--strict refuses such a log)",
                  InputWarning, stacklevel=4)
    return out


_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def _chunk_records(chunk: Chunk, out: _Scan, take: Any, where: str, path: Path,
                   skip: frozenset[int] = frozenset()) -> None:
    """The records of one chunk, as mcap's `breakup_chunk` reads them (the chunk's CRC
    checked), but Messages parsed with one struct call each: a log holds tens of
    thousands of them, and opening it was most of `radarmap map`'s time."""
    stream, _n = get_chunk_data_stream(chunk, validate_crc=True)
    data = stream.read(_n)
    off, n = 0, len(data)
    while off < n:
        if off + 9 > n:
            raise ValueError(f"record header at chunk offset {off} runs past the chunk's end")
        op = data[off]
        (length,) = struct.unpack_from("<Q", data, off + 1)
        body, end = off + 9, off + 9 + length
        if end > n:
            raise ValueError(f"record at chunk offset {off} ({length} bytes) runs past the chunk's end")
        if op == Opcode.MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise ValueError(f"Message at chunk offset {off} is {length} bytes (expected >= {_MESSAGE_HEAD.size})")
            channel_id, _seq, log_time, _pub = _MESSAGE_HEAD.unpack_from(data, body)
            if channel_id in skip:
                off = end
                continue
            ch = out.channels.get(channel_id)
            if ch is None:
                raise LogError(f"{path}: Message {where} cites unknown channel {channel_id}")
            out.messages.append((log_time, len(out.messages), ch.topic, data[body + _MESSAGE_HEAD.size:end]))
        elif op == Opcode.CHANNEL:
            take(Channel.read(ReadDataStream(io.BytesIO(data[body:end]))), where)
        elif op == Opcode.SCHEMA:
            take(Schema.read(ReadDataStream(io.BytesIO(data[body:end]))), where)
        off = end  # other record types inside a chunk are skipped, as breakup_chunk does


def _scan(path: Path, strict: bool = False) -> _Scan:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LogError(f"{path}: cannot be read ({exc.strerror})") from None
    if not data.startswith(MAGIC):
        raise LogError(f"{path}: not an MCAP file (bad magic at offset 0)")
    out = _Scan()
    off, n_rec = len(MAGIC), 0

    def take(rec: Any, where: str) -> None:
        if isinstance(rec, Schema):
            out.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            out.channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = out.channels.get(rec.channel_id)
            if ch is None:
                raise LogError(f"{path}: Message {where} cites unknown channel {rec.channel_id}")
            out.messages.append((rec.log_time, len(out.messages), ch.topic, rec.data))

    while off < len(data):
        n_rec += 1
        where = f"record #{n_rec} at offset {off}"
        if off + 9 > len(data):
            out.end_offset = off
            return _cut_off(path, out, f"{where} has an incomplete record header", strict)
        op = data[off]
        (length,) = struct.unpack_from("<Q", data, off + 1)
        body_start, body_end = off + 9, off + 9 + length
        name = _opname(op)
        if body_end > len(data):
            out.end_offset = off
            return _cut_off(path, out, f"inside {name} {where} ({len(data) - body_start} of {length} bytes)", strict)
        if op == Opcode.HEADER and n_rec != 1 or op != Opcode.HEADER and n_rec == 1:
            raise LogError(f"{path}: malformed: {name} {where} (expected Header first)")
        stream = ReadDataStream(io.BytesIO(data[body_start:body_end]))
        with _record_errors(path, f"{name} {where}"):
            if op == Opcode.CHUNK:
                _chunk_records(Chunk.read(stream), out, take, f"in Chunk {where}", path)
                out.chunks += 1
            elif op == Opcode.SCHEMA:
                take(Schema.read(stream), where)
            elif op == Opcode.CHANNEL:
                take(Channel.read(stream), where)
            elif op == Opcode.MESSAGE:
                take(Message.read(stream, length), where)
            elif op == Opcode.METADATA:
                md = Metadata.read(stream)
                out.metadata[md.name] = dict(md.metadata)
            elif op == Opcode.DATA_END:
                crc = DataEnd.read(stream).data_section_crc
                if crc != 0 and crc != zlib.crc32(data[:off]):
                    raise LogError(f"{path}: corrupt: data section CRC mismatch at DataEnd {where}")
                out.complete = True
                out.end_offset = off
                return out  # the summary that follows is only an index
            elif op == Opcode.FOOTER:
                break
        off = body_end
    out.end_offset = off
    return out


@contextmanager
def _record_errors(path: Path, what: str) -> Iterator[None]:
    """Any parse failure of the record `what` is corruption: one LogError naming it."""
    try:
        yield
    except LogError:
        raise
    except CRCValidationError:
        raise LogError(f"{path}: corrupt: CRC mismatch in {what}") from None
    except Exception as exc:
        raise LogError(f"{path}: malformed {what} ({type(exc).__name__}: {exc})") from None


def _scan_chunks(path: Path, plan: ChunkPlan) -> _Scan:
    """Only the chunks of a part's plan, each read at its offset in the chunk index
    (a worker holds its share of a log, not the whole file), each message's chunk
    ordinal in `message_chunk`. A chunk that is not where the index says raises LogError."""
    out = _Scan()
    out.channels.update(plan.channels)
    out.complete = True  # an index is only written by a finished log

    def take(rec: Any, _where: str) -> None:
        (out.schemas if isinstance(rec, Schema) else out.channels)[rec.id] = rec
    try:
        with open(path, "rb") as f:
            for ordinal, (offset, length) in plan.spans.items():
                f.seek(offset)
                data = f.read(length)
                where = f"in Chunk #{ordinal + 1} at offset {offset} (chunk index)"
                if length < 9 or len(data) != length or data[0] != Opcode.CHUNK:
                    raise LogError(f"{path}: malformed: no Chunk record of {length} bytes {where}")
                n_before = len(out.messages)
                with _record_errors(path, where[3:]):
                    chunk = Chunk.read(ReadDataStream(io.BytesIO(data[9:])))
                    _chunk_records(chunk, out, take, where, path, plan.skip)
                out.message_chunk.extend([ordinal] * (len(out.messages) - n_before))
                out.chunks += 1
    except OSError as exc:
        raise LogError(f"{path}: cannot be read ({exc.strerror})") from None
    return out


class _PoseTrack:
    """Planar poses over time; exact at logged times, interpolated between."""

    def __init__(self, poses: list[tuple[float, Pose2D]]) -> None:
        poses.sort(key=lambda p: p[0])
        self.t = [p[0] for p in poses]
        self.p = [p[1] for p in poses]

    def __len__(self) -> int:
        return len(self.t)

    def at(self, t_s: float) -> Pose2D | None:
        if not self.t:
            return None
        i = bisect_left(self.t, t_s)
        if i < len(self.t) and self.t[i] == t_s:
            return self.p[i]
        if i == 0:
            return self.p[0]
        if i == len(self.t):
            return self.p[-1]
        t0, t1, a, b = self.t[i - 1], self.t[i], self.p[i - 1], self.p[i]
        w = (t_s - t0) / (t1 - t0)
        dth = math.remainder(b.theta_rad - a.theta_rad, math.tau)
        return Pose2D(a.x_m + w * (b.x_m - a.x_m), a.y_m + w * (b.y_m - a.y_m), a.theta_rad + w * dth)


def _stamped_at(t_s: float, log_time_ns: int) -> bool:
    """A pose stamped exactly at its log time (as radarmap's writer logs them); not
    clamped like cv.time_ns: before 0 s every log time is 0 and says nothing."""
    return math.isfinite(t_s) and round(t_s * 1e9) == log_time_ns


def _range_axis(start_m: float, bin_m: float, n_bins: int) -> np.ndarray:
    return (start_m + np.arange(n_bins) * bin_m).astype(np.float32)


POSE_TRACKS = ("truth", "odometry")
"""Values of McapSource's `poses` option (`radarmap map --poses`)."""


@register_source
class McapSource(Source):
    """A radarmap MCAP log as a source of Measurement / LaserScan records.

    Attributes: `config` (the run's SensorConfig), `configs` (by revision),
    `run_info` (RunInfo), `metadata` (source metadata plus the MCAP metadata
    records under "mcap"), `complete` (False for a crashed, summary-less log).
    """

    kind = "mcap"
    extensions = (".mcap",)

    def __init__(self, path: str | Path, **options: Any) -> None:
        super().__init__(path, **options)
        if not self.path.is_file():
            raise LogError(f"{self.path}: no such log file")
        self._open_scan()
        self.complete = self._scan.complete
        self.configs: dict[int, Any] = {}
        self.run_info: RunInfo | None = None
        for log_time, _, topic, data in self._scan.messages:
            if topic == T.CONFIG:
                m = self._decode(pb.SensorConfig, data, topic, log_time)
                self.configs[m.revision] = self._config(m, topic, log_time)
            elif topic == T.RUN_INFO and self.run_info is None:
                m = self._decode(pb.RunInfo, data, topic, log_time)
                self.run_info = RunInfo(
                    source=m.source,
                    scene_name=m.scene_name,
                    seed=m.seed,
                    scene_yaml=m.scene_yaml,
                    config=self._config(m.config, topic, log_time),
                    radarmap_version=m.radarmap_version,
                )
        if self._plan is not None and self.options.get("whole_track"):
            self._read_whole_track()  # option `whole_track`: a log whose poses the chunk index cannot bound
        else:
            self._read_tracks(self._scan.messages)
        if self.run_info is None:
            self.run_info = RunInfo(source="unknown", config=self.configs.get(0) or next(iter(self.configs.values()), None))
        self.config = self.configs.get(0, self.run_info.config)
        self.metadata.update(
            {
                "complete": self.complete,
                "chunks": self._scan.chunks,
                "cut_off": self._scan.cut,
                "mcap": self._scan.metadata,
                "scene_name": self.run_info.scene_name,
                "run_source": self.run_info.source,
            }
        )

    def _open_scan(self) -> None:
        """The scan, in time order. Option `part=(k, n)` (tile-parallel mapping): only
        the chunks part k of n needs are read (radarmap.sources.mcap_parts), where the
        chunk index allows it; `measurements_slice(k, n)` then yields that part."""
        strict = bool(self.options.get("strict", False))
        part = self.options.get("part")
        self._plan = plan_part(self.path, *part) if part is not None else None
        self._own: tuple[int, int] | None = None
        if self._plan is not None:
            self._scan = _scan_chunks(self.path, self._plan)
            self._check_stamp_order()
            self._own = self._own_span()
        if self._own is None:  # no plan, or the index does not describe the file: read it whole
            self._plan = None
            self._scan = _scan(self.path, strict)
            self._check_stamp_order()
            self._scan.messages.sort(key=lambda m: (m[0], m[1]))  # time order, file order on ties
        self._whole_track = self._plan is None

    def _own_span(self) -> tuple[int, int] | None:
        """[i0, i1) of the part's own messages in time order; None when the file
        disagrees with its chunk index (the part then reads the file whole)."""
        sc, plan = self._scan, self._plan
        if plan is None:
            return None
        sc.messages.sort(key=lambda m: (m[0], m[1]))
        lo, hi = plan.own
        own = [i for i, m in enumerate(sc.messages) if lo <= sc.message_chunk[m[1]] < hi]
        if not own:
            return (0, 0)
        if own[-1] + 1 - own[0] != len(own):  # chunks that overlap in time after all
            return None
        return (own[0], own[-1] + 1)

    def _read_tracks(self, messages: list[tuple[int, int, str, bytes]]) -> None:
        """The pose tracks from these messages (time order); `_poses` is the one
        records carry (option `poses`)."""
        self._pose_msgs: list[tuple[float, Pose2D]] = []
        self._odom_msgs: list[tuple[float, Pose2D]] = []
        fox_msgs: list[tuple[int, bytes]] = []
        plan = None if self._whole_track else self._plan
        chunk_of = self._scan.message_chunk
        own_lo, own_hi = plan.own if plan is not None else (0, 0)
        off = 0
        for log_time, order, topic, data in messages:
            if plan is not None and topic in plan.pose_window:
                c = chunk_of[order]
                lo, hi = plan.pose_window[topic]
                if not lo <= c <= hi:  # a context chunk's poses would widen the track past unread ones
                    continue
            if topic in (T.POSE_2D, T.POSE_ODOM_2D):
                m = self._decode(pb.RobotPose, data, topic, log_time)
                dst = self._pose_msgs if topic == T.POSE_2D else self._odom_msgs
                dst.append((m.t_s, Pose2D(m.x_m, m.y_m, m.theta_rad)))
                if plan is not None and own_lo <= chunk_of[order] < own_hi and not _stamped_at(m.t_s, log_time):
                    off += 1
            elif topic == T.POSE:
                fox_msgs.append((log_time, data))
        if plan is not None:
            # Poses of this part's own chunks stamped other than their log time: the chunk
            # index cannot bound such a log's tracks; tile-parallel mapping then reads them whole.
            self.metadata["pose_stamps_off"] = off
        # Logs from other writers may carry only the Foxglove poses (decoded only then).
        fox_poses: list[tuple[float, Pose2D]] = []
        if not self._pose_msgs:
            for log_time, data in fox_msgs:
                p = self._decode(PoseInFrame, data, T.POSE, log_time).pose
                fox_poses.append((log_time * 1e-9, Pose2D(p.position.x, p.position.y, cv.quaternion_yaw(p.orientation))))
        self._poses = _PoseTrack(self._pose_msgs or fox_poses)
        self._odometry = _PoseTrack(self._odom_msgs)
        track_topic = T.POSE_2D if self._pose_msgs else T.POSE
        # `poses="odometry"`: measurements and scans carry the dead-reckoned
        # pose instead of the true one (to see what odometry drift does to a map).
        poses = self.options.get("poses", "truth")
        if poses not in POSE_TRACKS:
            raise LogError(f"{self.path}: poses: {poses!r} is invalid (expected one of {', '.join(POSE_TRACKS)})")
        if poses == "odometry":
            if not self._odom_msgs:
                raise LogError(
                    f"{self.path}: poses: 'odometry' is invalid for this log: it has no {T.POSE_ODOM_2D} "
                    "(expected a log simulated from a scene with robot.odometry_noise, or recorded from a server)"
                )
            self._poses, track_topic = self._odometry, T.POSE_ODOM_2D
        # A part's records must lie strictly inside the poses it read where the log has more beyond them.
        below, above = self._plan.pose_bound[track_topic] if self._plan is not None else (False, False)
        self._pose_limits = (self._poses.t[0] if below and len(self._poses) else -math.inf,
                             self._poses.t[-1] if above and len(self._poses) else math.inf)

    def _read_whole_track(self) -> None:
        """Every pose of the log (the whole file read once), for a part whose chunks do not bound its track."""
        self._whole_track = True
        self._read_tracks(sorted(_scan(self.path, bool(self.options.get("strict", False))).messages,
                                 key=lambda m: (m[0], m[1])))

    def _pose_at(self, t_s: float) -> Pose2D | None:
        lo, hi = self._pose_limits
        if not self._whole_track and not lo < t_s < hi:
            self._read_whole_track()  # outside the poses this part read (a long stretch without poses)
        return self._poses.at(t_s)

    def _check_stamp_order(self) -> None:
        """The measurement and scan topics' log times in file order: going back is an error, repeats are counted."""
        orders = {t: StampOrder(self.path, t) for t in (T.PROFILE, T.RAW, T.LASER)}
        for i, (log_time, _, topic, _data) in enumerate(self._scan.messages):
            if topic in orders:
                orders[topic].add(log_time, f"message #{i + 1} ({topic}, log time {log_time} ns)")
        for order in orders.values():
            order.report(self.metadata)

    @classmethod
    def can_open(cls, path: Path) -> bool:
        # By content, not name: a killed recorder leaves OUT.mcap.partial, and that is a readable log.
        if not path.is_file():
            return False
        profile = mcap_profile(path)
        return profile is not None and profile != "ros2"

    # -- helpers -------------------------------------------------------------
    def _decode(self, cls, data: bytes, topic: str, log_time: int):
        msg = cls()
        try:
            msg.ParseFromString(data)
        except DecodeError as exc:
            raise LogError(f"{self.path}: malformed {topic} message at log time {log_time} ns ({exc})") from None
        return msg

    def _config(self, m: pb.SensorConfig, topic: str, log_time: int):
        try:
            return cv.config_from_proto(m)
        except ValueError as exc:
            raise LogError(f"{self.path}: {topic} at log time {log_time} ns: {exc}") from None

    def topics(self) -> dict[str, int]:
        """Messages per topic."""
        out: dict[str, int] = {}
        for _, _, topic, _ in self._scan.messages:
            out[topic] = out.get(topic, 0) + 1
        return out

    def ground_truth_poses(self) -> Trajectory | None:
        if not self._pose_msgs:
            return None
        poses = sorted(self._pose_msgs, key=lambda p: p[0])
        return Trajectory(
            np.array([t for t, _ in poses]),
            np.array([p.x_m for _, p in poses]),
            np.array([p.y_m for _, p in poses]),
            np.array([p.theta_rad for _, p in poses]),
        )

    def odometry_poses(self) -> Trajectory | None:
        if not self._odom_msgs:
            return None
        poses = sorted(self._odom_msgs, key=lambda p: p[0])
        return Trajectory(*(np.array(c) for c in zip(*[(t, p.x_m, p.y_m, p.theta_rad) for t, p in poses])))

    # -- records -------------------------------------------------------------
    def measurements(self) -> Iterator[Measurement | LaserScan]:
        return self._records(0, len(self._scan.messages), None)

    def measurements_slice(self, k: int, n: int) -> Iterator[Measurement | LaserScan]:
        """Part k of n in time order; only its messages are decoded. Opened with
        `part=(k, n)` and a usable chunk index, the part is a run of whole chunks
        (and only those were read); otherwise messages [k·N/n, (k+1)·N/n). A profile
        whose raw IF frame lies in the part before carries none (the tile-parallel
        mappers read profiles only)."""
        return self._records(*self._part_start(k, n))

    def beam_rows_slice(self, k: int, n: int) -> Iterator[BeamRow | LaserScan]:
        """`measurements_slice(k, n)` with every measurement as a BeamRow (no raw IF
        decoded): what tile-parallel mapping routes, at a third of the cost."""
        return self._records(*self._part_start(k, n), rows=True)

    def _part_start(self, k: int, n: int) -> tuple[int, int, pb.LaserScanParams | None]:
        """[lo, hi) of part k of n in the time-ordered messages, and the laser parameters in force at lo."""
        part = self.options.get("part")
        if part is not None and tuple(part) != (k, n):
            raise InputError(f"slice: part {k} of {n} is invalid for a source opened for part {part[0]} of {part[1]}")
        lo, hi = self._own if self._own is not None else slice_bounds(len(self._scan.messages), k, n)
        for j in range(lo - 1, -1, -1):
            log_time, _, topic, data = self._scan.messages[j]
            if topic == T.LASER_PARAMS:
                return lo, hi, self._decode(pb.LaserScanParams, data, topic, log_time)
        return lo, hi, None

    def _records(self, lo: int, hi: int, laser: pb.LaserScanParams | None,
                 rows: bool = False) -> Iterator[Measurement | BeamRow | LaserScan]:
        raw_by_seq: dict[int, np.ndarray] = {}
        axes: dict[tuple[float, float, int], np.ndarray] = {}  # range axes, shared by equal headers
        for i in range(lo, hi):
            log_time, _, topic, data = self._scan.messages[i]
            if topic == T.RAW and not rows:
                m = self._decode(pb.RawFrame, data, topic, log_time)
                raw = np.frombuffer(m.samples_le_i16, dtype="<i2").astype(np.int16)
                if raw.size != m.n_samples:
                    raise LogError(
                        f"{self.path}: {topic} seq {m.header.seq}: {raw.size} samples is invalid "
                        f"(expected n_samples = {m.n_samples})"
                    )
                raw_by_seq[m.header.seq] = raw
            elif topic == T.PROFILE:
                m = self._decode(pb.RangeProfile, data, topic, log_time)
                if rows:
                    yield self._beam_row(m, axes, topic)
                else:
                    yield self._measurement(m, raw_by_seq.pop(m.header.seq, None), topic, log_time)
            elif topic == T.LASER_PARAMS:
                laser = self._decode(pb.LaserScanParams, data, topic, log_time)
            elif topic == T.LASER:
                m = self._decode(FoxLaserScan, data, topic, log_time)
                yield self._laser_scan(m, laser, log_time)

    def _profile_values(self, m: pb.RangeProfile, topic: str) -> tuple[np.ndarray, Pose2D]:
        """The amplitudes and the robot pose of a profile message; bad ones raise LogError."""
        h = m.header
        prof = np.frombuffer(m.amplitude_le_f32, dtype="<f4").astype(np.float32)
        if prof.size != m.n_bins:
            raise LogError(
                f"{self.path}: {topic} seq {h.seq}: {prof.size} bins is invalid (expected n_bins = {m.n_bins})"
            )
        robot = self._pose_at(h.t_s)
        if robot is None:
            raise LogError(f"{self.path}: {topic} seq {h.seq} at {h.t_s} s has no robot pose (no {T.POSE_2D} or {T.POSE})")
        return prof, robot

    def _beam_row(self, m: pb.RangeProfile, axes: dict[tuple[float, float, int], np.ndarray], topic: str) -> BeamRow:
        prof, r = self._profile_values(m, topic)
        h, mt = m.header, m.header.mount
        key = (m.range_start_m, m.range_bin_m, m.n_bins)
        rng = axes.get(key)
        if rng is None:
            rng = axes[key] = _range_axis(*key)
        return BeamRow(h.t_s, r.x_m, r.y_m, r.theta_rad, mt.x_m, mt.y_m, mt.z_m, mt.yaw_rad, h.pan_rad, h.beamwidth_rad,
                       rng, prof)

    def _measurement(self, m: pb.RangeProfile, raw: np.ndarray | None, topic: str, log_time: int) -> Measurement:
        h = m.header
        prof, robot = self._profile_values(m, topic)
        return Measurement(
            seq=h.seq,
            t_s=h.t_s,
            robot=robot,
            mount=cv.mount_from_proto(h.mount),
            pan_rad=h.pan_rad,
            beamwidth_rad=h.beamwidth_rad,
            range_m=_range_axis(m.range_start_m, m.range_bin_m, m.n_bins),
            profile=prof,
            raw_if=raw,
            config_revision=h.config_revision,
            config=self.configs.get(h.config_revision, self.config),
        )

    def _laser_scan(self, m: FoxLaserScan, params: pb.LaserScanParams | None, log_time: int) -> LaserScan:
        t_s = m.timestamp.seconds + m.timestamp.nanos * 1e-9
        ranges = np.asarray(m.ranges, dtype=np.float64)
        if params is not None and params.n_beams == ranges.size:
            inc, max_r, yaw = params.angle_increment_rad, params.max_range_m, params.mount_yaw_rad
        else:  # not written by radarmap: derive what foxglove carries
            inc = (m.end_angle - m.start_angle) / max(ranges.size - 1, 1)
            finite = ranges[np.isfinite(ranges)]
            max_r, yaw = float(finite.max()) if finite.size else 0.0, 0.0
        if params is not None and cv.time_ns(params.t_s) == log_time:
            t_s = params.t_s  # exact float time
        robot = self._pose_at(t_s)
        if robot is None:
            raise LogError(f"{self.path}: {T.LASER} at log time {log_time} ns has no robot pose")
        return LaserScan(
            t_s=t_s,
            robot=robot,
            angle_min_rad=m.start_angle,
            angle_increment_rad=inc,
            ranges_m=ranges,
            max_range_m=max_r,
            mount_yaw_rad=yaw,
        )
