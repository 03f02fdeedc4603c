"""Thesis 6.3.1, Fig. 6.11: "chaotic" measurements from millimetre moves.

Setup of 6.1.2 (aluminium sheet), the sensor moved from 1.30 m to 1.40 m in
1 mm steps, 10 measurements each. The period is the strongest periodicity of
the responses around the target along the move.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.characterize import common as c
from radarmap.characterize.range_accuracy import sweep

NAME = "interference"
THESIS_PERIOD_MM = (6.0, 7.0)
PERIODS_MM = np.arange(3.0, 20.0001, 0.05)


def dominant_period_mm(pos_mm: np.ndarray, profs: np.ndarray) -> tuple[float, np.ndarray]:
    """Period (mm) maximising the summed periodogram over bins, and the periodogram."""
    x = profs - profs.mean(axis=0)
    ph = np.exp(-2j * np.pi * pos_mm[:, None] / PERIODS_MM[None, :])  # (positions, periods)
    power = (np.abs(x.T @ ph) ** 2).sum(axis=0)
    return float(PERIODS_MM[int(np.argmax(power))]), power


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    n = settings.reps(10, 3)
    true_m = np.round(np.arange(1.30, 1.40 + 1e-9, 0.001), 4)
    axis, profs = sweep(settings, 288, true_m, n)
    near = (axis > 0.9) & (axis < 3.2)  # the target and its second-order echo
    period, power = dominant_period_mm(true_m * 1000.0, profs[:, near])
    _plot(axis, true_m, profs, period, power, out_dir)
    return {"period_mm": round(period, 2)}


def _plot(axis, true_m, profs, period, power, out_dir) -> None:
    plt = c.pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [3, 2]})
    im = ax.pcolormesh(axis, true_m, profs / profs.max(), shading="nearest", cmap="viridis")
    ax.set_xlim(0, 4)
    ax.set_xlabel("range bin [m]")
    ax.set_ylabel("sensor–target distance [m]")
    fig.colorbar(im, ax=ax, label="response / max")
    ax.set_title("Responses for 1 mm moves (thesis Fig. 6.11)")
    bx.plot(PERIODS_MM, power / power.max(), color="tab:blue")
    bx.axvspan(*THESIS_PERIOD_MM, color="tab:orange", alpha=0.3, label="thesis 6–7 mm")
    bx.axvline(period, color="k", ls="--", label=f"simulated {period:.2f} mm")
    bx.set_xlabel("period along the move [mm]")
    bx.set_ylabel("periodogram / max")
    bx.set_title("Periodicity of the responses")
    bx.legend()
    c.save(fig, out_dir, "interference.png")
