"""`radarmap status --server ADDR`: ask a sensor server how it is doing.

Exits 0 when the server answers (printing counters, health and clients), 1 when
it does not answer within the timeout.
"""

from __future__ import annotations

import json
import sys
from typing import Optional

import typer

from radarmap.client import DEFAULT_ADDRESS, RadarClient, ServerError


def register(app: typer.Typer) -> None:
    @app.command("status")
    def _cmd(
        server: str = typer.Option(DEFAULT_ADDRESS, "--server", help="HOST:PORT of the sensor server."),
        token: Optional[str] = typer.Option(None, "--token", envvar="RADARMAP_TOKEN", help="Bearer token."),
        timeout_s: float = typer.Option(5.0, "--timeout", help="Seconds to wait for an answer."),
        as_json: bool = typer.Option(False, "--json", help="Print the full status as JSON."),
    ) -> None:
        """Print the sensor server's status; exit 0 when it answers."""
        try:
            with RadarClient(server, token=token, timeout_s=timeout_s, retry_s=0.0) as c:
                st = c.status()
                cfg = c.get_config()
        except ServerError as exc:
            print(f"radarmap: {exc}", file=sys.stderr)
            raise typer.Exit(1)
        if as_json:
            print(json.dumps({"status": st, "config": cfg}, indent=2, sort_keys=True))
            return
        print(f"server {server}: {'healthy' if st['healthy'] else 'UNHEALTHY: ' + st['health']}")
        print(f"  front end {st['frontend']}, pan {st['pan_source']}, version {st['version']}")
        pace = "as fast as possible" if st["as_fast_as_possible"] else f"{st['rate_hz']:.1f} Hz"
        print(f"  {'running' if st['running'] else 'HELD'}, {pace}, sensor time {st['sensor_time_s']:.3f} s")
        print(
            f"  acquired {st['acquired']}, processed {st['processed']}, published {st['published']}, "
            f"sent {st['sent_total']}, dropped {st['dropped_total']}, front-end errors {st['frontend_errors']}"
        )
        print(
            f"  config revision {cfg['revision']}: {cfg['pattern']} SLOPE {cfg['slope']} NINCR {cfg['nincr']} "
            f"BW {cfg['bw_mhz']:g} MHz divisor {cfg['divisor']} samples {cfg['samples']} padding {cfg['padding']} "
            f"(bin {cfg['range_bin_m']:.3f} m, max {cfg['max_range_m']:.1f} m)"
        )
        sw = st["sweep"] or {}
        print(f"  sweep ±{sw.get('amplitude_rad', 0.0):.3f} rad, period {sw.get('period_s', 0.0):g} s")
        print(f"  clients {len(st['clients'])} now, {st['clients_total']} ever")
        for cl in st["clients"]:
            print(
                f"    #{cl['id']} {cl['peer']} {cl['rpc']} {cl['kind']}: sent {cl['sent']}, dropped {cl['dropped']}, "
                f"queued {cl['queued']}/{cl['queue_capacity']}"
            )
