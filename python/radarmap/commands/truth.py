"""`radarmap truth LOG -o DIR`: the lidar ground truth of a recorded building
(radarmap.pipeline.truth)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from radarmap.commands.timebase_options import scan_period_option, speed_option


def register(app: typer.Typer) -> None:
    @app.command("truth")
    def _cmd(
        log: Path = typer.Argument(..., help="CARMEN log (.log/.log.gz) with corrected poses."),
        output: Path = typer.Option(..., "-o", "--output", help="Directory to write into."),
        resolution: float = typer.Option(0.1, "--resolution", help="Cell size (m)."),
        material: str = typer.Option("brick", "--material", help="Material of the scene's walls."),
        speed: Optional[float] = speed_option(),
        scan_period: Optional[float] = scan_period_option(),
    ) -> None:
        """Lidar ground truth of a log: map_server map, PNG, and the radar scene for the simulator."""
        from radarmap.pipeline.truth import make_truth
        from radarmap.sources.timebase import timebase_options

        with timebase_options(speed_m_per_s=speed, scan_period_s=scan_period):
            s = make_truth(log, output, resolution_m=resolution, material=material)
        typer.echo(f"wrote {output}: {', '.join(s['files'])}; {s['occupied']} occupied, {s['free']} free cells "
                   f"({s['shape'][1]}×{s['shape'][0]} at {resolution} m), {s['walls']} wall segments")
