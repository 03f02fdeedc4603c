"""`radarmap report -o DIR [--quick]`: map quality of every algorithm on every
evaluation case (radarmap.pipeline.report); writes DIR/report.md and PNG panels."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("report")
    def _cmd(
        output: Path = typer.Option(..., "-o", "--output", help="Directory for report.md and the panels."),
        quick: bool = typer.Option(False, "--quick", help="Fewer measurements and cases: a smoke run."),
    ) -> None:
        """Score every mapping algorithm on the thesis scenes, the CARMEN buildings and the Oxford radar scans."""
        from radarmap.pipeline.report import run_report

        path = run_report(output, quick=quick)
        typer.echo(f"wrote {path}")
