"""`radarmap simulate` (placeholder until implemented)."""

import typer


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def _cmd() -> None:
        """Not implemented yet."""
        raise typer.Exit(1)
