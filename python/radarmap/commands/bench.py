"""`radarmap bench [--json] [--quick] [--only NAME]`: throughput numbers.

The benchmarks live in radarmap/bench/ (one module per area, see its
__init__). Progress goes to stderr; with --json the last line of stdout is one
JSON object with every key.
"""

from __future__ import annotations

import json
import os
import sys
import time
from typing import Optional

import typer

from radarmap.errors import InputError


def _reexec_single_threaded() -> None:
    """Thread-pool sizes are read when the libraries load, so when run as the
    `radarmap` program, restart once with them pinned to 1."""
    from radarmap.bench.timing import THREAD_VARS

    if os.environ.get("RADARMAP_BENCH_PINNED") == "1":
        return
    prog = os.path.basename(sys.argv[0])
    if prog not in ("radarmap", "cli.py", "__main__.py"):
        return  # embedded (tests, notebooks): best effort via pin_single_thread
    env = dict(os.environ, RADARMAP_BENCH_PINNED="1", **{v: "1" for v in THREAD_VARS})
    sys.stdout.flush()
    os.execve(sys.executable, [sys.executable, "-m", "radarmap.cli", *sys.argv[1:]], env)


def run_benches(only: Optional[str], quick: bool) -> dict:
    from radarmap.bench import BENCHES
    from radarmap.bench.timing import pin_single_thread

    pin_single_thread()
    if only is not None and only not in BENCHES:
        raise InputError(f"--only: '{only}' is invalid (expected one of {', '.join(BENCHES)})")
    result: dict = {}
    for name, fn in BENCHES.items():
        if only is not None and name != only:
            continue
        t0 = time.perf_counter()
        print(f"bench {name} ...", file=sys.stderr, flush=True)
        keys = fn(quick=quick)
        print(f"bench {name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
        result.update(keys)
    return result


def register(app: typer.Typer) -> None:
    @app.command("bench")
    def _cmd(
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object (last line of output)."),
        quick: bool = typer.Option(False, "--quick", help="Short rounds (smoke test; rough numbers)."),
        only: Optional[str] = typer.Option(None, "--only", help="Run one area (processing, sim, mapping, server)."),
    ) -> None:
        """Measure throughput: processing, simulation and more (one core)."""
        _reexec_single_threaded()
        result = run_benches(only, quick)
        if as_json:
            typer.echo(json.dumps(result, sort_keys=True))
        else:
            width = max((len(k) for k in result), default=0)
            for k, v in sorted(result.items()):
                typer.echo(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
