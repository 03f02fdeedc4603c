"""`radarmap characterize EXPERIMENT [--config FILE] [--out DIR] [--quick] [--json]`:
the thesis's sensor experiments in simulation (radarmap/characterize/).

--config is a YAML file with optional `propagation:`, `if_chain:` and
`materials:` sections merged into every experiment scene, `floor:` (the
environment's floor, e.g. with `clutter_db`, used by experiments that model
the room) and `seed:`.
With --json the last line printed is one JSON object with the figures.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Optional

import typer
import yaml

from radarmap.errors import InputError


def _settings(config: Optional[Path], quick: bool):
    from radarmap.characterize.common import Settings

    s = Settings(quick=quick)
    if config is not None:
        from radarmap.yamlio import read_yaml

        d = read_yaml(config) or {}
        if not isinstance(d, dict):
            raise InputError(f"--config: '{config}' is invalid (expected a mapping)")
        unknown = set(d) - {"propagation", "if_chain", "materials", "floor", "seed"}
        if unknown:
            raise InputError(f"--config: unknown key(s) {', '.join(sorted(unknown))} (expected propagation, if_chain, materials, floor, seed)")
        s.seed = int(d.get("seed", s.seed))
        s.overrides = {k: d[k] for k in ("propagation", "if_chain", "materials", "floor") if k in d}
    return s


def run(experiment: str, config: Optional[Path], out: Optional[Path], quick: bool) -> dict:
    from radarmap.characterize import EXPERIMENTS, report

    names = list(EXPERIMENTS) if experiment == "all" else [experiment]
    if experiment != "all" and experiment not in EXPERIMENTS:
        raise InputError(f"EXPERIMENT: '{experiment}' is invalid (expected one of {', '.join(EXPERIMENTS)}, all)")
    settings = _settings(config, quick)
    out_dir = Path(out) if out is not None else (Path("characterize") if experiment == "all" else None)
    results: dict = {}
    seconds: dict = {}
    for name in names:
        t0 = time.perf_counter()
        print(f"characterize {name} ...", file=sys.stderr, flush=True)
        results[name] = EXPERIMENTS[name](settings, out_dir)
        seconds[name] = time.perf_counter() - t0
        print(f"characterize {name}: {seconds[name]:.1f} s", file=sys.stderr, flush=True)
    if experiment == "all":
        plots = sorted(str(p) for p in out_dir.glob("*.png"))
        report.write(out_dir, results, plots, seconds)
        return results
    return results[experiment]


def register(app: typer.Typer) -> None:
    @app.command("characterize")
    def _cmd(
        experiment: str = typer.Argument(..., help="beam, range-accuracy, materials, incidence, interference, multipath, doppler or all."),
        config: Optional[Path] = typer.Option(None, "--config", help="YAML with propagation/if_chain/materials overrides and seed."),
        out: Optional[Path] = typer.Option(None, "--out", help="Directory for the PNG plots (and report.md for 'all')."),
        quick: bool = typer.Option(False, "--quick", help="Reduced size: fewer repetitions, coarser mesh."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object (last line of output)."),
    ) -> None:
        """Re-create the thesis's sensor experiments (6.1–6.3) in simulation."""
        result = run(experiment, config, out, quick)
        if as_json:
            typer.echo(json.dumps(result, sort_keys=True))
        else:
            typer.echo(yaml.safe_dump(result, sort_keys=False, allow_unicode=True).rstrip())
