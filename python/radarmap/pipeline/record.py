"""Recording a sensor server: the pipeline behind `radarmap record`. A server's
stream goes into an MCAP log in the same format as `radarmap simulate` (so
`radarmap map run.mcap` works on it): range profiles, raw IF frames (unless
--no-raw), the configuration and every change of it, and — from the sim front
end — the true robot poses and odometry.

The log is written to OUT.partial and renamed when complete
(radarmap.atomic.partial_log); Ctrl-C ends the recording cleanly. Frames the server had to drop for this client show as
sequence gaps; the summary line counts them.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from radarmap.atomic import partial_log
from radarmap.client import RadarClient, ServerError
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
    reconnect_s: float = 30.0,
) -> dict:
    """Records until `duration_s` seconds or `count` frames; returns a summary.
    A server lost mid-run is waited for `reconnect_s` seconds (a restart
    resumes the recording, the frames missed show as a gap), then the
    recording ends early with what it got."""
    from radarmap.proto_gen.radarmap.v1 import sensor_service_pb2 as spb
    from radarmap.recording import McapRecorder, RunInfo
    from radarmap.recording.convert import config_from_proto

    if duration_s is not None and not duration_s > 0:
        raise InputError(f"--duration: {duration_s} is invalid (expected a positive number of seconds)")
    if count is not None and count < 1:
        raise InputError(f"--count: {count} is invalid (expected a positive integer)")
    if duration_s is None and count is None:
        raise InputError("--duration/--count: give at least one (how long to record)")
    if not (reconnect_s >= 0 and math.isfinite(reconnect_s)):
        raise InputError(f"--reconnect-s: {reconnect_s} is invalid (expected a number of seconds ≥ 0)")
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
        with partial_log(out) as partial, McapRecorder(partial, info, write_raw=write_raw) as rec:
            rec.write_config(config, revision, 0.0)
            kind = "both" if write_raw else "profile"
            try:
                for f in client.stream(kind, queue_capacity=1024, duration_s=duration_s,
                                       reconnect=reconnect_s > 0, max_reconnect_s=reconnect_s):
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
