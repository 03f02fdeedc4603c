"""`radarmap record --server ADDR -o run.mcap [--duration S]`: record a sensor
server's stream into an MCAP log (radarmap.pipeline.record)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from radarmap.client import DEFAULT_ADDRESS


def register(app: typer.Typer) -> None:
    @app.command("record")
    def _cmd(
        server: str = typer.Option(DEFAULT_ADDRESS, "--server", help="HOST:PORT of the sensor server."),
        output: Path = typer.Option(..., "-o", "--output", help="MCAP log to write."),
        duration: Optional[float] = typer.Option(None, "--duration", help="Seconds to record (default 10 unless --count)."),
        count: Optional[int] = typer.Option(None, "--count", help="Stop after this many frames."),
        token: Optional[str] = typer.Option(None, "--token", envvar="RADARMAP_TOKEN", help="Bearer token."),
        no_raw: bool = typer.Option(False, "--no-raw", help="Do not log raw IF samples (profiles only)."),
        reconnect_s: float = typer.Option(30.0, "--reconnect-s",
                                          help="How long to wait for a lost server to come back before "
                                               "ending the recording (s; 0 = end at once)."),
    ) -> None:
        """Record a sensor server's stream into an MCAP log (same format as simulate)."""
        if duration is None and count is None:
            duration = 10.0
        from radarmap.pipeline.record import record

        s = record(server, output, duration_s=duration, count=count, token=token, write_raw=not no_raw,
                   reconnect_s=reconnect_s)
        size_mb = output.stat().st_size / 1e6
        print(
            f"wrote {s['path']}: {s['frames']} frames from {s['frontend']} (seq {s['first_seq']}–{s['last_seq']}, "
            f"{s['dropped']} dropped) in {s['wall_s']:.1f} s, {size_mb:.1f} MB"
        )
        if s["ended_early"]:
            print(f"radarmap: warning: the recording ended early, kept every frame received ({s['ended_early']})",
                  file=sys.stderr)
            raise typer.Exit(1)
