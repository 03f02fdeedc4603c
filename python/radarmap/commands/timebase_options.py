"""The `--speed` / `--scan-period` options of the commands that read CARMEN logs (truth, simulate, eval):
how a log with broken time stamps gets its time base back (radarmap.sources.timebase)."""

from __future__ import annotations

from typing import Optional

import typer

from radarmap.sources.timebase import DEFAULT_SPEED_M_PER_S


def speed_option() -> Optional[float]:
    return typer.Option(None, "--speed", metavar="M_PER_S",
                        help=f"Logs with broken time stamps: space the scans by their path at this speed "
                             f"(default {DEFAULT_SPEED_M_PER_S} m/s). Given, it re-times any log.")


def scan_period_option() -> Optional[float]:
    return typer.Option(None, "--scan-period", metavar="S",
                        help="Logs with broken time stamps: space the scans this many seconds apart instead.")
