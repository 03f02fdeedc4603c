"""`radarmap record --server ADDR -o run.mcap [--duration S]`: record a sensor
server's stream into an MCAP log, in the same format as `radarmap simulate`
(so `radarmap map run.mcap` works on it): range profiles, raw IF frames
(unless --no-raw), the configuration and every change of it, and — from the
sim front end — the true robot poses and odometry.

The log is written to OUT.partial and renamed when complete; Ctrl-C ends the
recording cleanly. Frames the server had to drop for this client show as
sequence gaps; the summary line counts them.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Optional

import typer

from radarmap.client import DEFAULT_ADDRESS, RadarClient, ServerError
from radarmap.errors import InputError


def record(
    server: str,
    out: Path,
    *,
    duration_s: float | None = None,
    count: int | None = None,
    token: str | None = None,
    write_raw: bool = True,
    timeout_s: float = 5.0,
) -> dict:
    """Records until `duration_s` seconds or `count` frames; returns a summary."""
    from radarmap.proto_gen.radarmap.v1 import sensor_service_pb2 as spb
    from radarmap.recording import McapRecorder, RunInfo
    from radarmap.recording.convert import config_from_proto

    if duration_s is not None and not duration_s > 0:
        raise InputError(f"--duration: {duration_s} is invalid (expected a positive number of seconds)")
    if count is not None and count < 1:
        raise InputError(f"--count: {count} is invalid (expected a positive integer)")
    if duration_s is None and count is None:
        raise InputError("--duration/--count: give at least one (how long to record)")
    partial = out.with_name(out.name + ".partial")
    out.parent.mkdir(parents=True, exist_ok=True)
    n = gaps = 0
    first_seq = last_seq = None
    ended_early = None
    t0 = time.perf_counter()
    with RadarClient(server, token=token, timeout_s=timeout_s) as client:
        status = client.status()
        cfg_msg = client._call("GetConfig", spb.GetConfigRequest(), retry=True)
        config, revision = config_from_proto(cfg_msg), cfg_msg.revision
        frontend = status.get("frontend", "")
        scene_name = frontend.split(":", 1)[1] if frontend.startswith("sim:") else ""
        info = RunInfo(source="record", scene_name=scene_name, config=config)
        try:
            with McapRecorder(partial, info, write_raw=write_raw) as rec:
                rec.write_config(config, revision, 0.0)
                kind = "both" if write_raw else "profile"
                try:
                    for f in client.stream(kind, queue_capacity=1024, duration_s=duration_s):
                        if f.revision != revision:
                            cur = client._call("GetConfig", spb.GetConfigRequest(), retry=True)
                            # The server reports the newest config; a frame's revision
                            # is older only when several changes raced — cite it anyway.
                            rec.write_config(config_from_proto(cur), f.revision, f.t_s)
                            revision = f.revision
                        if f.odometry is not None:
                            rec.write_pose(f.t_s, f.odometry, odometry=True)
                        rec.write_measurement(f.to_measurement())
                        if last_seq is not None and f.seq > last_seq + 1:
                            gaps += f.seq - last_seq - 1
                        first_seq = f.seq if first_seq is None else first_seq
                        last_seq = f.seq
                        n += 1
                        if count is not None and n >= count:
                            break
                except KeyboardInterrupt:
                    pass
                except ServerError as exc:
                    # The server went away mid-run: keep what was recorded.
                    if n == 0:
                        raise
                    ended_early = str(exc)
            os.replace(partial, out)
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
    return {
        "path": str(out),
        "frames": n,
        "dropped": gaps,
        "first_seq": first_seq,
        "last_seq": last_seq,
        "wall_s": time.perf_counter() - t0,
        "frontend": frontend,
        "ended_early": ended_early,
    }


def register(app: typer.Typer) -> None:
    @app.command("record")
    def _cmd(
        server: str = typer.Option(DEFAULT_ADDRESS, "--server", help="HOST:PORT of the sensor server."),
        output: Path = typer.Option(..., "-o", "--output", help="MCAP log to write."),
        duration: Optional[float] = typer.Option(None, "--duration", help="Seconds to record (default 10 unless --count)."),
        count: Optional[int] = typer.Option(None, "--count", help="Stop after this many frames."),
        token: Optional[str] = typer.Option(None, "--token", envvar="RADARMAP_TOKEN", help="Bearer token."),
        no_raw: bool = typer.Option(False, "--no-raw", help="Do not log raw IF samples (profiles only)."),
    ) -> None:
        """Record a sensor server's stream into an MCAP log (same format as simulate)."""
        if duration is None and count is None:
            duration = 10.0
        s = record(server, output, duration_s=duration, count=count, token=token, write_raw=not no_raw)
        size_mb = output.stat().st_size / 1e6
        print(
            f"wrote {s['path']}: {s['frames']} frames from {s['frontend']} (seq {s['first_seq']}–{s['last_seq']}, "
            f"{s['dropped']} dropped) in {s['wall_s']:.1f} s, {size_mb:.1f} MB"
        )
        if s["ended_early"]:
            print(f"radarmap: warning: the recording ended early, kept every frame received ({s['ended_early']})",
                  file=sys.stderr)
            raise typer.Exit(1)
