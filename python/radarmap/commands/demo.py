"""`radarmap demo`: simulate a built-in scene, map it, picture and report it
(radarmap.pipeline.demo)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from radarmap.pipeline.demo import DEFAULT_OUTDIR, DEFAULT_SCENE


def register(app: typer.Typer) -> None:
    @app.command("demo")
    def _cmd(
        output: Path = typer.Option(DEFAULT_OUTDIR, "-o", "--output", help="Directory for the log, map files, picture and report."),
        scene: str = typer.Option(DEFAULT_SCENE, "--scene", help="Built-in scene name or scene file."),
        duration: Optional[float] = typer.Option(None, "--duration", help="Seconds to simulate (default: the whole trajectory)."),
        algorithm: str = typer.Option("arc-carving", "--algorithm", help="arc-carving (default) | thesis | bayes | octomap."),
    ) -> None:
        """Simulate a built-in indoor scene, map it (arc-carving by default), write map files, a picture and a report."""
        from rich.console import Console

        from radarmap.pipeline.demo import run_demo

        out = Console()
        f = run_demo(output, scene=scene, duration_s=duration, algorithm=algorithm)
        out.print(f"[bold]radarmap demo[/]: {f['measurements']} measurements simulated in {f['simulate_s']} s, "
                  f"mapped in {f['map_s']} s ({f['map_measurements_per_s']}/s)")
        out.print(f"  walls found: recall {f['recall']}, precision {f['precision']}, holes {f['wall_holes']} cells")
        out.print(f"  wrote {f['outdir']}/: map.yaml map.pgm map.png map.npz config.yaml run.mcap report.md map_vs_scene.png")
