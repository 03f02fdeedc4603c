"""`radarmap map LOG -o OUTDIR`: build an occupancy map from a recorded log
(radarmap.pipeline.map does the work; this is the command line and the summary)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import typer


def _print_summary(s: dict[str, Any], algo: str, log: Path, res: float, outdir: Path) -> None:
    from rich.console import Console

    out = Console()
    h, w = s["shape"]
    rate = s["integrated"] / s["seconds"] if s["seconds"] > 0 else float("nan")
    skipped = ", ".join(f"{k} {v}" for k, v in s["skipped"].items()) or "none"
    out.print(f"[bold]{algo}[/] map of {log}: {s['integrated']} measurements integrated ({rate:.0f}/s), skipped: {skipped}")
    out.print(
        f"  {w} × {h} cells of {res * 100:g} cm ({w * res:.1f} × {h * res:.1f} m), origin "
        f"({s['origin_xy_m'][0]:.2f}, {s['origin_xy_m'][1]:.2f}) m, {s['known_cells']} known, "
        f"{s['cells_updated']} cell updates"
    )
    if "submaps" in (s.get("slam") or {}):  # the Lambda SLAM's (the spinning radars' odometry has its own summary)
        out.print(f"  {slam_line(s['slam'])}")
    out.print(f"  wrote {', '.join(p.name for p in s['paths'].values())} to {outdir}")


def slam_line(slam: dict[str, Any]) -> str:
    """The Lambda SLAM's summary in one line: submaps, loop closures and, when it chose among runs, which it kept."""
    from radarmap.slam.lambda_slam import kept_run

    line = (f"slam: {slam['submaps']} submaps, {slam.get('loops_accepted', 0)} loop closures "
            f"({slam.get('loops_rejected_by_kernel', 0)} rejected by the kernel)")
    checks = slam.get("cross_check") or []
    if checks:
        kept = next(c for c in checks if c["chosen"])
        line += (f"; of {len(checks)} runs kept {kept_run(checks)}, whose passes agree best "
                 f"({kept['agreement']:.3f}; the defaults' {checks[0]['agreement']:.3f})")
    return line


def _map_parallel(log: Path, outdir: Path, algo: str, res: float, params: dict[str, Any], poses: str,
                  kind: str | None, strict: bool, quiet: bool, workers: int | None, scheduler: str | None,
                  unit_tiles: int, viewers: bool) -> None:
    from rich.console import Console

    from radarmap.errors import InputError
    from radarmap.mapping.tiling import check_tile_exact, check_unit_tiles
    from radarmap.pipeline.parallel_map import check_workers, dask_client, run_map_parallel

    if viewers:
        raise InputError("--workers: the live viewers (--rerun, --rerun-save, --foxglove) are invalid with "
                         "tile-parallel mapping (expected one of them, or map in one process)")
    check_workers(workers, scheduler)
    check_tile_exact(algo)
    check_unit_tiles(unit_tiles)
    if not log.exists():
        raise InputError(f"log: {str(log)!r} is invalid (no such file or directory)")
    with dask_client(workers, scheduler) as client:
        s = run_map_parallel(log, outdir, client, algo, res, params, input_name=str(log), poses=poses, strict=strict,
                             kind=kind, unit_tiles=unit_tiles, progress=not quiet, console=Console(stderr=True))
    _print_summary(s, algo, log, res, outdir)
    p = s["parallel"]
    Console().print(f"  {p['workers']} workers: {p['parts']} parts read, {p['units']} units of {p['unit_tiles']}×"
                    f"{p['unit_tiles']} tiles, each measurement replayed in {p['replication']:.2f} units on average")


def register(app: typer.Typer) -> None:
    @app.command("map")
    def _cmd(
        log: Path = typer.Argument(..., help="Log to map (MCAP, CARMEN, bag, …; anything radarmap.sources opens)."),
        outdir: Path = typer.Option(..., "-o", "--output", help="Directory for map.yaml/pgm/png/npz and config.yaml."),
        algorithm: Optional[str] = typer.Option(None, "--algorithm", help="arc-carving (default) | thesis | bayes | octomap."),
        resolution: Optional[float] = typer.Option(None, "--resolution", help="Cell size in metres (default 0.05)."),
        config: Optional[Path] = typer.Option(None, "--config", help="Mapper config YAML (e.g. a previous config.yaml)."),
        arc: Optional[str] = typer.Option(None, "--arc", help="exact | line: cells of each range bin (thesis, bayes only)."),
        poses: str = typer.Option("truth", "--poses", help="truth | odometry (radarmap MCAP logs) | slam (estimated from the radar, with odometry where the log has it; docs/slam.md) | none (scans in the sensor frame; spinning-radar datasets without poses)."),
        kind: Optional[str] = typer.Option(None, "--kind", help="Force a reader where the layout is ambiguous (e.g. boreas-radar, mulran-radar, radiate, oxford-radar, carmen, mcap)."),
        strict: bool = typer.Option(False, "--strict", help="Refuse a log cut off mid-write (default: map what came before the cut, with a warning)."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
        rerun: bool = typer.Option(False, "--rerun", help="Also stream to a Rerun viewer (spawned)."),
        rerun_save: Optional[Path] = typer.Option(None, "--rerun-save", help="Also write a Rerun .rrd file."),
        foxglove: bool = typer.Option(False, "--foxglove", help="Also serve a live Foxglove WebSocket (port 8765)."),
        workers: Optional[int] = typer.Option(None, "--workers", help="Map tile-parallel on a Dask LocalCluster of N worker processes (thesis, bayes; identical map). Default: one process."),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Map tile-parallel on an existing Dask cluster (tcp://HOST:8786); the log and -o must be at the same paths on every worker."),
        unit_tiles: int = typer.Option(16, "--unit-tiles", help="With --workers/--scheduler: a work unit's side in 64-cell tiles."),
    ) -> None:
        """Build an occupancy map from a log."""
        from rich.console import Console

        from radarmap.pipeline.map import map_options, open_map_source, run_map
        from radarmap.sinks.viewers import attach_viewers

        algo, res, params = map_options(algorithm, resolution, config, arc)
        if workers is not None or scheduler is not None:
            _map_parallel(log, outdir, algo, res, params, poses, kind, strict, quiet, workers, scheduler, unit_tiles,
                          viewers=rerun or rerun_save is not None or foxglove)
            return
        source = open_map_source(log, poses, strict=strict, kind=kind)
        # The viewers are shown run_map's own mapper: one map, built once.
        viewer = attach_viewers(rerun, rerun_save, foxglove)
        source = viewer.tee(source)
        try:
            s = run_map(source, outdir, algo, res, params, input_name=str(log), progress=not quiet,
                        console=Console(stderr=True), poses=poses, viewer=viewer)
        finally:
            viewer.close()
        _print_summary(s, algo, log, res, outdir)
