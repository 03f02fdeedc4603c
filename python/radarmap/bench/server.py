"""Sensor-server throughput and latency on loopback: the real `radarmap-server`
binary with the sim front end (built-in `indoor` scene, Table 4.1) running as
fast as possible, and Python `RadarClient`s streaming range profiles.

Keys:
- stream_frames_per_s_1: frames/s one client receives (and decodes to numpy);
- stream_frames_per_s_8: frames/s received by 8 clients together (threads of one
  process, so the Python side is usually the limit);
- latency_p50_ms / latency_p99_ms: host-clock delay from the start of a frame's
  acquisition (FrameHeader.acquired_unix_ns) to its receipt by one Python client
  (queue of 4 frames) while the server paces at the sensor's full rate.
- latency_p50_ms_8 / latency_p99_ms_8 / latency_p999_ms_8: the same delay with 8
  clients streaming at once while the server paces at the sensor's full rate
  (the Lambda's maximum measurement rate at Table 4.1), measured by the Rust
  `latency_probe` (crates/radarmap-server/examples: 8 gRPC clients in one
  process, so the figure is the server's and the transport's, not a Python
  client's); latency_delivered_fraction_8 is 1.0 when none of them lost a frame.
The server runs in its own process; it is skipped (no keys) when it cannot be
found; the 8-client keys are skipped when the probe is not built
(`cargo build --release -p radarmap-server --example latency_probe`).
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np


def _stream_rate(address: str, n_clients: int, duration_s: float) -> float:
    from radarmap.client import RadarClient

    counts = [0] * n_clients
    start = threading.Barrier(n_clients + 1)

    def run(i: int) -> None:
        with RadarClient(address, timeout_s=10) as c:
            start.wait()
            for _ in c.stream("profile", queue_capacity=256, duration_s=duration_s, reconnect=False):
                counts[i] += 1

    threads = [threading.Thread(target=run, args=(i,), daemon=True) for i in range(n_clients)]
    for t in threads:
        t.start()
    start.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join(duration_s + 30)
    return sum(counts) / max(time.perf_counter() - t0, 1e-9)


def _latency(address: str, n_frames: int) -> tuple[float, float]:
    from radarmap.client import RadarClient

    lat = []
    with RadarClient(address, timeout_s=10) as c:
        for i, f in enumerate(c.stream("profile", queue_capacity=4, duration_s=60, reconnect=False)):
            if i >= 50:  # warm-up
                lat.append(f.latency_s * 1e3)
            if len(lat) >= n_frames:
                break
    a = np.asarray(lat)
    return float(np.percentile(a, 50)), float(np.percentile(a, 99))


def _probe_binary() -> Path | None:
    from radarmap.pipeline.server import repo_root

    exe = repo_root() / "target" / "release" / "examples" / "latency_probe"
    return exe if exe.is_file() else None


def _latency_8(address: str, rate_hz: float, quick: bool) -> dict[str, float]:
    probe = _probe_binary()
    if probe is None:
        print("bench server: 8-client latency skipped (build the probe: cargo build --release -p "
              "radarmap-server --example latency_probe)", file=sys.stderr)
        return {}
    frames = 300 if quick else 2500
    out = subprocess.run([str(probe), address, "8", str(frames), "50"], capture_output=True, text=True,
                         timeout=120 + 2 * frames / rate_hz)
    if out.returncode != 0:
        print(f"bench server: latency probe failed: {out.stderr.strip()}", file=sys.stderr)
        return {}
    r = json.loads(out.stdout.strip().splitlines()[-1])
    return {"latency_p50_ms_8": r["p50_ms"], "latency_p99_ms_8": r["p99_ms"], "latency_p999_ms_8": r["p999_ms"],
            # 1.0 when no client lost a frame (the probe counts seq gaps)
            "latency_delivered_fraction_8": r["frames"] / max(r["frames"] + r["lost"], 1),
            "latency_rate_hz_8": rate_hz}


def bench(quick: bool = False) -> dict[str, float]:
    from radarmap.pipeline.server import server_command, start_server

    try:
        server_command(build=False)
    except Exception as exc:  # noqa: BLE001
        print(f"bench server: skipped ({exc})", file=sys.stderr)
        return {}
    from radarmap import SensorConfig

    duration = 0.5 if quick else 3.0
    srv = start_server("indoor", "127.0.0.1:0", as_fast_as_possible=True)
    try:
        r1 = _stream_rate(srv.address, 1, duration)
        r8 = _stream_rate(srv.address, 8, duration)
    finally:
        srv.stop()
    # Latency at the sensor's own full rate: a server running as fast as possible outpaces any client, and its
    # frames would wait in the queue and the socket buffers rather than in the server.
    rate_hz = SensorConfig().max_measurement_rate_hz
    srv = start_server("indoor", "127.0.0.1:0", extra=["--rate-hz", f"{rate_hz:.3f}"])
    try:
        p50, p99 = _latency(srv.address, 200 if quick else 2000)
        many = _latency_8(srv.address, rate_hz, quick)
    finally:
        srv.stop()
    return {
        "stream_frames_per_s_1": r1,
        "stream_frames_per_s_8": r8,
        "latency_p50_ms": max(p50, 1e-6),
        "latency_p99_ms": max(p99, 1e-6),
        **many,
    }
