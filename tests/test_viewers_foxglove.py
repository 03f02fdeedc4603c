"""The live Foxglove server publishes the MCAP log's topics and schemas: a
WebSocket client (foxglove.sdk.v1 protocol) sees them advertised, subscribes and
receives protobuf messages that decode to the logged values."""

from __future__ import annotations

import json
import struct
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from recording_helpers import synthetic_records  # noqa: E402

pytest.importorskip("foxglove")
from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb  # noqa: E402
from radarmap.recording import topics as T  # noqa: E402
from radarmap.sinks.foxglove_sink import MAP_TOPIC, FoxgloveSink  # noqa: E402
from websockets.sync.client import connect  # noqa: E402


def _recv_json(ws, op: str, timeout_s: float = 5.0) -> dict:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        msg = ws.recv(timeout=max(0.05, t_end - time.monotonic()))
        if isinstance(msg, str):
            d = json.loads(msg)
            if d.get("op") == op:
                return d
    raise AssertionError(f"no {op!r} message within {timeout_s} s")


def test_foxglove_server_advertises_log_topics_and_streams_messages():
    records = synthetic_records(n=20, raw=False)
    sink = FoxgloveSink(port=0)
    try:
        for r in records[:6]:
            sink.write(r)  # channels exist once something was logged on them
        from radarmap.mapping import Mapper

        m = Mapper()
        for r in records:
            m.integrate(r)
        sink.map(m.map())
        with connect(f"ws://127.0.0.1:{sink.port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"], open_timeout=5,
                     compression=None) as ws:
            info = _recv_json(ws, "serverInfo")
            assert info["name"] == "radarmap"
            channels: dict[str, dict] = {}
            t_end = time.monotonic() + 5
            while time.monotonic() < t_end and T.PROFILE not in channels:
                adv = _recv_json(ws, "advertise")
                channels.update({c["topic"]: c for c in adv["channels"]})
            for topic, schema in [
                (T.PROFILE, "radarmap.v1.RangeProfile"),
                (T.POSE, "foxglove.PoseInFrame"),
                (T.POSE_2D, "radarmap.v1.RobotPose"),
                (T.TF, "foxglove.FrameTransforms"),
                (T.LASER, "foxglove.LaserScan"),
                (T.CONFIG, "radarmap.v1.SensorConfig"),
                (T.RUN_INFO, "radarmap.v1.RunInfo"),
                (MAP_TOPIC, "foxglove.Grid"),
            ]:
                assert topic in channels, (topic, sorted(channels))
                assert channels[topic]["schemaName"] == schema
                assert channels[topic]["encoding"] == "protobuf"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channels[T.PROFILE]["id"]}]}))
            time.sleep(0.3)  # let the subscription land before publishing
            for r in records[6:]:
                sink.write(r)
            got = []
            t_end = time.monotonic() + 5
            while time.monotonic() < t_end and len(got) < 3:
                msg = ws.recv(timeout=max(0.05, t_end - time.monotonic()))
                if isinstance(msg, bytes) and msg[0] == 0x01:
                    sub_id, log_time = struct.unpack_from("<IQ", msg, 1)
                    assert sub_id == 7
                    got.append((log_time, pb.RangeProfile.FromString(msg[13:])))
            assert len(got) >= 3
            meas = [r for r in records[6:] if hasattr(r, "profile")]
            log_time, prof = got[0]
            first = meas[0]
            assert prof.header.seq == first.seq
            assert log_time == round(first.t_s * 1e9)
            np.testing.assert_array_equal(np.frombuffer(prof.amplitude_le_f32, "<f4"), first.profile.astype(np.float32))
    finally:
        sink.close()
    assert sink.counts[T.PROFILE] == len([r for r in records if hasattr(r, "profile")])


def test_layout_file_names_the_published_topics():
    layout = json.loads((Path(__file__).resolve().parents[1] / "foxglove" / "radarmap-layout.json").read_text())
    text = json.dumps(layout)
    for topic in (T.LASER, MAP_TOPIC, T.PROFILE, T.POSE_2D):
        assert topic in text, topic
    assert "configById" in layout and "layout" in layout
