"""`radarmap gui (LOG | --server HOST:PORT) [--port P] [--no-browser]`: a
browser GUI (http://127.0.0.1:P/) showing the range profile, a waterfall, the
map as it is built and the server status, with a sensor configuration form,
MCAP recording and map saving. See docs/gui.md."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from radarmap.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("gui")
    def _cmd(
        log: Optional[Path] = typer.Argument(None, help="MCAP log to replay (or give --server)."),
        server: Optional[str] = typer.Option(None, "--server", help="HOST:PORT of a sensor server (radarmap serve)."),
        token: Optional[str] = typer.Option(None, "--token", envvar="RADARMAP_TOKEN", help="Bearer token for --server."),
        port: int = typer.Option(8050, "--port", help="Port of the GUI on 127.0.0.1 (0 = any free port)."),
        no_browser: bool = typer.Option(False, "--no-browser", help="Do not open a browser."),
        output_dir: Path = typer.Option(Path("."), "--output-dir", help="Where recordings and saved maps go."),
        speed: float = typer.Option(1.0, "--speed", help="Replay speed (×real time)."),
        loop: bool = typer.Option(False, "--loop", help="Replay the log in a loop."),
        paused: bool = typer.Option(False, "--paused", help="Start a replay paused."),
        resolution: float = typer.Option(0.05, "--resolution", help="Map cell size in metres."),
        algorithm: str = typer.Option("arc-carving", "--algorithm", help="Mapper: arc-carving (default) | thesis | bayes | octomap."),
        poses: str = typer.Option("truth", "--poses", help="Robot poses of the live map: truth (the source's poses) | "
                                  "slam (estimated online from the radar and the odometry, docs/slam.md)."),
        rerun: bool = typer.Option(False, "--rerun", help="Also stream to a Rerun viewer (spawned)."),
        rerun_save: Optional[Path] = typer.Option(None, "--rerun-save", help="Also write a Rerun .rrd file."),
        foxglove: bool = typer.Option(False, "--foxglove", help="Also serve a Foxglove WebSocket (port 8765)."),
    ) -> None:
        """Browser GUI for a live sensor server or a recorded log."""
        from radarmap.gui.app import GuiApp, serve
        from radarmap.gui.sources import LiveSource, ReplaySource
        from radarmap.sinks.viewers import attach_viewers

        if (log is None) == (server is None):
            raise InputError("gui: give either a LOG to replay or --server HOST:PORT (not both)")
        if poses not in ("truth", "slam"):
            raise InputError(f"--poses: {poses!r} is invalid (expected truth or slam)")
        if not 0 <= port <= 65535:
            raise InputError(f"--port: {port} is invalid (expected 0 … 65535)")
        if log is not None:
            if not log.exists():
                raise InputError(f"LOG: {log} does not exist")
            source = ReplaySource(log, speed=speed, loop=loop, autoplay=not paused, poses=poses)
        else:
            source = LiveSource(server, token=token)
        viewer = attach_viewers(rerun=rerun, rerun_save=rerun_save, foxglove=foxglove)
        gui = GuiApp(source, output_dir=output_dir, viewer=viewer,
                     mapper_options={"resolution_m": resolution, "algorithm": algorithm, "poses": poses})
        serve(gui, port, open_browser=not no_browser)
