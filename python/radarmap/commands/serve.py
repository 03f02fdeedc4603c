"""`radarmap serve [--scene FILE] [--bind ADDR] [--as-fast-as-possible]`: run the
sensor server in the foreground (radarmap.pipeline.server finds the binary)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Optional

import typer

from radarmap.errors import InputError
from radarmap.pipeline.server import DEFAULT_BIND, check_bind, server_args, server_command


def _tls_args(tls_cert: Path | None, tls_key: Path | None) -> list[str]:
    if (tls_cert is None) != (tls_key is None):
        raise InputError("tls-cert/tls-key: give both or neither")
    if tls_cert is None:
        return []
    for name, path in (("--tls-cert", tls_cert), ("--tls-key", tls_key)):
        if not Path(path).is_file():
            raise InputError(f"{name}: {path} does not exist (expected a PEM file)")
    return ["--tls-cert", str(tls_cert), "--tls-key", str(tls_key)]


def register(app: typer.Typer) -> None:
    @app.command("serve")
    def _cmd(
        scene: Optional[str] = typer.Option(None, "--scene", help="Scene file or built-in name (default: indoor)."),
        bind: str = typer.Option(DEFAULT_BIND, "--bind", help="HOST:PORT; non-loopback needs --token."),
        as_fast_as_possible: bool = typer.Option(False, "--as-fast-as-possible", help="No real-time pacing."),
        frontend: str = typer.Option("sim", "--frontend", help="sim, spidev or tone."),
        token: Optional[str] = typer.Option(None, "--token", envvar="RADARMAP_TOKEN", help="Bearer token clients must send."),
        tls_cert: Optional[Path] = typer.Option(None, "--tls-cert", help="TLS certificate (PEM)."),
        tls_key: Optional[Path] = typer.Option(None, "--tls-key", help="TLS key (PEM)."),
    ) -> None:
        """Run the sensor server (gRPC radarmap.v1.RadarSensor) in the foreground."""
        if frontend not in ("sim", "spidev", "tone"):
            raise InputError(f"frontend: '{frontend}' is invalid (expected sim, spidev or tone)")
        if token:
            # Through the environment, not argv: argv is visible to every user in `ps`.
            os.environ["RADARMAP_TOKEN"] = token
        extra = _tls_args(tls_cert, tls_key)
        check_bind(bind)
        cmd = server_command()
        args = server_args(scene, bind, as_fast_as_possible=as_fast_as_possible, frontend=frontend, extra=extra)
        sys.stdout.flush()
        sys.stderr.flush()
        if os.name == "posix":
            # Become the server: signals (Ctrl-C, SIGTERM from a supervisor) reach it directly.
            os.execv(cmd[0], [*cmd, *args])
        proc = subprocess.Popen([*cmd, *args])
        try:
            rc = proc.wait()
        except KeyboardInterrupt:
            proc.send_signal(signal.SIGINT)
            rc = proc.wait(timeout=10)
        raise typer.Exit(rc)
