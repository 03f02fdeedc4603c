"""Faults: a client killed mid-stream, random bytes to the port, oversized and
malformed messages, a flood of configuration changes during streaming. The
server keeps serving and its state stays consistent. Loopback only, bounded."""

from __future__ import annotations

import random
import signal
import socket
import subprocess
import sys
import time

import grpc
import pytest
from radarmap.client import RadarClient
from radarmap.errors import InputError
from test_server_helpers import Collector, client, launch, server  # noqa: F401 (fixtures)


def _wait(pred, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < t_end, f"timed out waiting for {what}"
        time.sleep(0.05)


def _still_serving(address):
    with RadarClient(address, timeout_s=10) as c:
        fr = c.measure(2)
        assert len(fr) == 2 and fr[1].seq == fr[0].seq + 1
        st = c.status()
        assert st["healthy"], st["health"]
        assert st["acquired"] >= st["processed"] >= st["published"] - 0
        return st


def test_client_killed_mid_stream_is_cleaned_up(server):
    script = (
        "import sys; from radarmap.client import RadarClient\n"
        "c = RadarClient(sys.argv[1])\n"
        "for i, f in enumerate(c.stream('both')):\n"
        "    if i == 5: print('streaming', flush=True)\n"
    )
    procs = [
        subprocess.Popen([sys.executable, "-c", script, server.address], stdout=subprocess.PIPE, text=True)
        for _ in range(3)
    ]
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "streaming"
        with RadarClient(server.address) as c:
            assert sum(1 for x in c.status()["clients"] if x["rpc"] == "Stream") == 3
            for p in procs:
                p.send_signal(signal.SIGKILL)
                p.wait(timeout=10)
            _wait(lambda: not [x for x in c.status()["clients"] if x["rpc"] == "Stream"], 15, "dead clients removed")
            assert c.status()["clients_total"] >= 3
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    _still_serving(server.address)


def test_random_bytes_to_the_port(server):
    host, port = server.address.rsplit(":", 1)
    rng = random.Random(7)
    preface = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"
    for i in range(40):
        with socket.create_connection((host, int(port)), timeout=5) as s:
            payload = bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 4096)))
            if i % 4 == 1:
                payload = preface + payload  # valid preface, garbage frames
            elif i % 4 == 2:
                payload = b"GET / HTTP/1.1\r\nHost: x\r\n\r\n" + payload
            try:
                s.sendall(payload)
                s.settimeout(0.5)
                s.recv(1024)
            except OSError:
                pass
    # Half-open connections that never speak.
    idle = [socket.create_connection((host, int(port)), timeout=5) for _ in range(10)]
    try:
        _still_serving(server.address)
    finally:
        for s in idle:
            s.close()
    _still_serving(server.address)


def test_oversized_and_malformed_messages(server):
    channel = grpc.insecure_channel(server.address, options=[("grpc.max_send_message_length", 64 << 20)])
    grpc.channel_ready_future(channel).result(timeout=10)
    raw_set = channel.unary_unary("/radarmap.v1.RadarSensor/SetConfig", request_serializer=lambda b: b, response_deserializer=lambda b: b)
    # 1 MiB unknown field (tag 100, length-delimited): over the 64 KiB request limit.
    big = 1 << 20
    n, varint = big, b""
    while True:
        byte = n & 0x7F
        n >>= 7
        varint += bytes([byte | (0x80 if n else 0)])
        if not n:
            break
    payload = b"\xa2\x06" + varint + b"x" * big
    with pytest.raises(grpc.RpcError) as ei:
        raw_set(payload, timeout=10)
    assert ei.value.code() in (grpc.StatusCode.OUT_OF_RANGE, grpc.StatusCode.RESOURCE_EXHAUSTED)
    assert "65536" in ei.value.details()
    # Malformed protobuf.
    with pytest.raises(grpc.RpcError) as ei:
        raw_set(b"\xff\xff\xff\xff\x0f\x01", timeout=10)
    assert ei.value.code() in (grpc.StatusCode.INTERNAL, grpc.StatusCode.INVALID_ARGUMENT)
    # Unknown method.
    unknown = channel.unary_unary("/radarmap.v1.RadarSensor/Nope", request_serializer=lambda b: b, response_deserializer=lambda b: b)
    with pytest.raises(grpc.RpcError) as ei:
        unknown(b"", timeout=10)
    assert ei.value.code() == grpc.StatusCode.UNIMPLEMENTED
    channel.close()
    with RadarClient(server.address) as c:
        assert c.get_config()["revision"] == 1, "state unchanged"
        # A Measure whose response would exceed the message limit is refused up front.
        c.set_config(divisor=1, samples=16384, padding=64)
        with pytest.raises(InputError, match=r"^count: 100 is invalid"):
            c.measure(100)
        big_frame = c.measure(1, raw=True, profile=True, timeout_s=60)[0]
        assert big_frame.profile.shape == (16384 * 64 // 2 + 1,)
    _still_serving(server.address)


def test_flood_of_config_changes_during_streaming(server):
    cols = [Collector(server.address, kind="both", duration_s=20, queue_capacity=4096).start() for _ in range(3)]
    _wait(lambda: all(c.seqs for c in cols), 15, "streams started")
    accepted: dict[int, int] = {1: 288}
    rejected = 0
    choices = [288, 384, 480, 192, 96]
    rng = random.Random(3)
    t_end = time.monotonic() + 6.0
    with RadarClient(server.address) as c:
        i = 0
        while time.monotonic() < t_end and i < 600:
            i += 1
            if i % 5 == 0:
                try:
                    c.set_config(divisor=rng.choice([0, 513, 1000]))
                except InputError as exc:
                    assert str(exc).startswith("divisor: ")
                    rejected += 1
                continue
            s = rng.choice(choices)
            cfg = c.set_config(samples=s)
            accepted[cfg["revision"]] = s
        final = c.get_config()
        for col in cols:
            col.stop.set()
    for col in cols:
        col.join(30)
    assert rejected > 0 and len(accepted) > 50
    assert final["revision"] == max(accepted) and final["samples"] == accepted[final["revision"]]
    for col in cols:
        col.assert_in_order()
        assert col.revisions == sorted(col.revisions), "revisions never go back"
        assert set(col.revisions) <= set(accepted)
    # Every frame is entirely of one configuration (raw length = samples of its revision).
    with RadarClient(server.address) as c:
        frames = []
        it = c.stream("both", queue_capacity=64, duration_s=10)
        c.set_config(samples=384)
        for f in it:
            frames.append(f)
            if len(frames) > 20:
                break
        it.close()
        rev = c.get_config()["revision"]
    assert frames[-1].revision == rev and frames[-1].raw.shape == (384,)
    st = _still_serving(server.address)
    assert st["config_revision"] == rev


def test_record_keeps_what_it_got_when_the_server_dies(tmp_path):
    """A server that goes away mid-recording: the frames received are kept."""
    import subprocess
    import sys
    import time

    from radarmap.sources.mcap import McapSource

    srv = launch()
    out = tmp_path / "r.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "radarmap.cli", "record", "--server", srv.address,
                             "-o", str(out), "--duration", "30", "--reconnect-s", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    from radarmap.client import RadarClient

    try:
        # Until the server has sent the recorder 40 frames (a count, not a time: the
        # recorder's start-up is slow on a loaded machine); the deadline bounds a hang.
        deadline, sent = time.monotonic() + 60.0, 0
        with RadarClient(srv.address) as c:
            while time.monotonic() < deadline and proc.poll() is None:
                sent = int(c.status().get("sent_total", 0))
                if sent >= 40:
                    break
                time.sleep(0.1)
        assert sent >= 40, f"the server sent the recorder {sent} frames in 60 s"
    finally:
        srv.stop()
    t_stop = time.monotonic()
    _, err = proc.communicate(timeout=120)
    # It waited --reconnect-s 2 for the server, not the default 30 s.
    assert time.monotonic() - t_stop < 20, "the recorder waited too long for the lost server"
    assert proc.returncode == 1, err
    assert "ended early" in err
    frames = [m for m in McapSource(out).measurements() if hasattr(m, "profile")]
    assert len(frames) > 20
    assert not out.with_name(out.name + ".partial").exists()


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_record_refuses_a_bad_reconnect_wait_before_connecting(tmp_path, bad):
    from radarmap.errors import InputError
    from radarmap.pipeline.record import record

    with pytest.raises(InputError, match=r"--reconnect-s: .* is invalid \(expected a number of seconds ≥ 0\)"):
        record("127.0.0.1:1", tmp_path / "r.mcap", duration_s=1.0, reconnect_s=bad)
    assert not any(tmp_path.iterdir()), "nothing written"
