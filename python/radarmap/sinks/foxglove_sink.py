"""A live Foxglove WebSocket server publishing a radarmap session with the
same topics and protobuf schemas as the MCAP logs (docs/logs.md), so Foxglove
shows a live run with the same layout as a recorded one
(foxglove/radarmap-layout.json).

    sink = FoxgloveSink(port=8765)          # ws://127.0.0.1:8765
    for rec in records: sink.write(rec)
    sink.map(mapdata)                       # extra live-only topic /map (foxglove.Grid)
    sink.close()

The messages are built by the MCAP recorder's own code (a subclass whose output
goes to WebSocket channels instead of a file), so a live topic and the logged
one can never disagree. Needs the optional `foxglove-sdk` package.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData
from radarmap.recording import convert as cv
from radarmap.recording import topics as T
from radarmap.recording.run_info import RunInfo
from radarmap.recording.writer import McapRecorder, run_info_to_proto

MAP_TOPIC = "/map"  # foxglove.Grid, live only (the logs carry no map)
DEFAULT_PORT = 8765


def _require_foxglove():
    try:
        import foxglove  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError(
            "--foxglove: the foxglove-sdk package is not installed (pip install 'radarmap[viewers]')"
        ) from None
    return foxglove


class _ChannelRecorder(McapRecorder):
    """McapRecorder whose messages go to Foxglove channels, not to a file."""

    def __init__(self, publish, run_info: RunInfo | None) -> None:
        super().__init__("/dev/null", run_info, write_raw=False)
        self._publish = publish

    def open(self) -> "_ChannelRecorder":
        self._writer = True  # type: ignore[assignment]  # "open" for McapRecorder's checks
        self._put(T.RUN_INFO, run_info_to_proto(self.run_info), 0.0)
        self._write_config(self.run_info.config, revision=0, t_s=0.0)
        return self

    def close(self) -> None:
        self._writer = None

    def _put(self, topic: str, msg, t_s: float) -> None:
        self._publish(topic, msg, cv.time_ns(t_s))
        self.counts[topic] = self.counts.get(topic, 0) + 1


class FoxgloveSink:
    """Foxglove WebSocket server on host:port (port 0 = any free port; see
    `.port`). Raw IF is not published by default (it is large and Foxglove
    cannot plot it); pass `raw=True` to include /radar/raw."""

    def __init__(
        self,
        port: int = DEFAULT_PORT,
        host: str = "127.0.0.1",
        run_info: RunInfo | None = None,
        *,
        raw: bool = False,
        name: str = "radarmap",
    ) -> None:
        foxglove = _require_foxglove()
        from mcap_protobuf.schema import build_file_descriptor_set

        self._fox = foxglove
        self._fds = build_file_descriptor_set
        self._ctx = foxglove.Context()
        self._channels: dict[str, Any] = {}
        self._lock = threading.Lock()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=int(port), context=self._ctx)
        except Exception as exc:  # the SDK raises its own error types
            raise InputError(f"--foxglove: cannot listen on {host}:{port} ({exc})") from None
        self.host = host
        self._rec = _ChannelRecorder(self._publish, run_info)
        self._rec.write_raw = raw
        self._rec.open()
        self.closed = False

    @property
    def port(self) -> int:
        return int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    @property
    def counts(self) -> dict[str, int]:
        return dict(self._rec.counts)

    def _channel(self, topic: str, msg) -> Any:
        ch = self._channels.get(topic)
        if ch is None:
            desc = msg.DESCRIPTOR
            schema = self._fox.Schema(
                name=desc.full_name,
                encoding="protobuf",
                data=self._fds(type(msg)).SerializeToString(),
            )
            ch = self._fox.Channel(topic, schema=schema, message_encoding="protobuf", context=self._ctx)
            self._channels[topic] = ch
        return ch

    def _publish(self, topic: str, msg, log_time_ns: int) -> None:
        self._channel(topic, msg).log(msg.SerializeToString(), log_time=log_time_ns)

    # -- the viewer-sink interface --------------------------------------------
    def write(self, record) -> None:
        """A Measurement or LaserScan, as the recorder would log it."""
        if self.closed:
            return
        with self._lock:
            self._rec.write(record)

    def write_config(self, config, revision: int, t_s: float) -> None:
        with self._lock:
            self._rec.write_config(config, revision, t_s)

    def map(self, m: MapData, t_s: float = 0.0) -> None:
        """The map as a foxglove.Grid on /map: one float32 field `occupancy`
        (p(O), NaN where unknown) that Foxglove's 3D panel colour-maps."""
        if self.closed:
            return
        from foxglove_schemas_protobuf.Grid_pb2 import Grid
        from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
        from foxglove_schemas_protobuf.Pose_pb2 import Pose
        from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
        from foxglove_schemas_protobuf.Vector2_pb2 import Vector2
        from foxglove_schemas_protobuf.Vector3_pb2 import Vector3

        occ = np.asarray(m.occupancy, dtype=np.float32).copy()
        occ[~np.asarray(m.known, dtype=bool)] = np.nan
        h, w = occ.shape
        if not (h and w):
            return
        grid = Grid(
            timestamp=cv.timestamp(t_s),
            frame_id=T.WORLD_FRAME,
            pose=Pose(
                position=Vector3(x=m.origin_xy_m[0], y=m.origin_xy_m[1], z=0.0),
                orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            column_count=w,
            cell_size=Vector2(x=m.resolution_m, y=m.resolution_m),
            row_stride=w * 4,
            cell_stride=4,
            fields=[PackedElementField(name="occupancy", offset=0, type=PackedElementField.FLOAT32)],
            data=np.ascontiguousarray(occ, dtype="<f4").tobytes(),  # row 0 = smallest y, as Grid expects
        )
        with self._lock:
            self._publish(MAP_TOPIC, grid, cv.time_ns(t_s))
            self._rec.counts[MAP_TOPIC] = self._rec.counts.get(MAP_TOPIC, 0) + 1

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self._server.stop()
        except Exception:  # pragma: no cover - already stopped
            pass


__all__ = ["FoxgloveSink", "MAP_TOPIC", "DEFAULT_PORT"]
