"""Doppler: a target moving at known radial speeds (thesis 3.x: ≈ 0.12 m range
shift per m/s on a saw sweep; triangle sweeps separate range and speed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.characterize import common as c
from radarmap.processing import detect, range_profile, triangle_range_rate

NAME = "doppler"
RANGE_M = 6.0
THESIS_SHIFT_M_PER_MPS = 0.12


def _target(v_mps: float) -> dict:
    # Receding (+) along the boresight.
    return {"kind": "point", "position": [RANGE_M, 0.0], "rcs_dbsm": 20, "velocity": [float(v_mps), 0.0]}


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    speeds = np.array([-2.0, -1.0, 0.0, 1.0, 2.0]) if settings.quick else np.arange(-3.0, 3.01, 0.5)
    n = settings.reps(10, 3)
    saw = c.config(288, padding=16)
    tri = c.config(288, pattern="triangle")
    apparent, tri_rate = [], []
    for v in speeds:
        sc = c.scene(settings, f"doppler-{v}", targets=[_target(v)], fixed_gain=False)
        inst = c.Instrument(sc, saw, settings.seed)
        est = []
        for _ in range(n):
            d = detect(range_profile(inst.sim.measure_at(0.0, 0.0, c.SENSOR_HEIGHT_M, 0.0), saw), saw, method="max-response")
            est.append(float(d.range_m[0]))
        apparent.append(np.mean(est))
        inst_t = c.Instrument(sc, tri, settings.seed)
        raw = np.stack([inst_t.sim.measure_at(0.0, 0.0, c.SENSOR_HEIGHT_M, 0.0) for _ in range(n)])
        tri_rate.append(float(np.nanmean(triangle_range_rate(raw, tri).range_rate_mps)))
    apparent = np.array(apparent)
    tri_rate = np.array(tri_rate)
    slope = float(np.polyfit(speeds, apparent, 1)[0])
    err = float(np.max(np.abs(tri_rate - speeds)))
    _plot(speeds, apparent, slope, tri_rate, out_dir)
    return {"shift_m_per_mps": round(slope, 4), "triangle_speed_error_mps": round(err, 4)}


def _plot(speeds, apparent, slope, tri_rate, out_dir) -> None:
    plt = c.pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax.plot(speeds, apparent - RANGE_M, "o", label="saw: apparent − true range")
    ax.plot(speeds, slope * speeds + (apparent - RANGE_M).mean() - slope * speeds.mean(), "-", label=f"fit {slope:.3f} m per m/s")
    ax.plot(speeds, THESIS_SHIFT_M_PER_MPS * speeds, "k--", label="thesis ≈ 0.12 m per m/s")
    ax.set_xlabel("radial speed [m/s] (+ receding)")
    ax.set_ylabel("range shift [m]")
    ax.set_title("Saw sweep: Doppler range shift")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    bx.plot(speeds, tri_rate, "o", label="triangle estimate")
    bx.plot(speeds, speeds, "k--", label="true")
    bx.set_xlabel("true radial speed [m/s]")
    bx.set_ylabel("estimated range rate [m/s]")
    bx.set_title("Triangle sweep: range rate")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    c.save(fig, out_dir, "doppler.png")
