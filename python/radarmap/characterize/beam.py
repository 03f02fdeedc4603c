"""Thesis 6.1.1, Fig. 6.2–6.3: the transceiver characteristic.

Corner reflector 4 m away at sensor height; the sensor panned and tilted on a
1° mesh, 10 measurements per node, 480 samples (5 ramps). The level at each
node is the reflector's reading, relative to boresight.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from radarmap.characterize import common as c

NAME = "beam"
RANGE_M = 4.0
THESIS = {"beamwidth_deg": 26.0, "sidelobe1_db": -1.0, "sidelobe2_db": -4.5}


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    step = 3.0 if settings.quick else 1.0
    n = settings.reps(10, 2)
    pan = np.arange(-40.0, 40.0 + 1e-9, step)
    tilt = np.arange(-40.0, 40.0 + 1e-9, step)
    sc = c.scene(settings, "beam", targets=[c.reflector(RANGE_M, 0.0)])
    inst = c.Instrument(sc, c.config(480), seed=settings.seed)
    level = np.zeros((len(tilt), len(pan)))
    for i, t in enumerate(tilt):
        for j, p in enumerate(pan):
            prof = inst.mean_profile(n, 0.0, 0.0, math.radians(p), math.radians(t))
            level[i, j] = c.reading(prof, inst.range_m, RANGE_M)
    db = c.db20(level / level[np.argmin(np.abs(tilt)), np.argmin(np.abs(pan))])
    h = db[np.argmin(np.abs(tilt))]
    v = db[:, np.argmin(np.abs(pan))]
    beamwidth = c.half_power_width_deg(pan, h)
    s1, s2 = _sidelobes(tilt, v)
    _plot(pan, tilt, db, h, v, beamwidth, s1, s2, out_dir)
    return {"beamwidth_deg": round(beamwidth, 2), "sidelobe1_db": round(s1, 2), "sidelobe2_db": round(s2, 2)}


def _sidelobes(tilt: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Mean of the peaks on both sides in the first (5…19°) and second (19…35°) sidelobe bands."""
    def band(lo: float, hi: float) -> float:
        peaks = [v[(tilt >= lo) & (tilt <= hi)].max(), v[(tilt <= -lo) & (tilt >= -hi)].max()]
        return float(np.mean(peaks))

    return band(7.0, 19.0), band(19.0, 35.0)


def _plot(pan, tilt, db, h, v, bw, s1, s2, out_dir) -> None:
    plt = c.pyplot()
    fig, ax = plt.subplots(figsize=(7, 5.5))
    im = ax.pcolormesh(pan, tilt, np.maximum(db, -30), shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=ax, label="response rel. boresight [dB]")
    ax.set_xlabel("pan (horizontal) [deg]")
    ax.set_ylabel("tilt (vertical) [deg]")
    ax.set_title(f"Transceiver characteristic (thesis Fig. 6.2)\nreflector at {RANGE_M:.0f} m, 480 samples")
    c.save(fig, out_dir, "beam_cartesian.png")

    fig = plt.figure(figsize=(11, 5))
    for k, (ang, lev, title, note) in enumerate([
        (tilt, v, "vertical cross-section", f"sidelobes {s1:+.1f} / {s2:+.1f} dB (thesis ≈ −1 / −4…−5 dB)"),
        (pan, h, "horizontal cross-section", f"−3 dB beamwidth {bw:.1f}° (thesis 26°)"),
    ]):
        ax = fig.add_subplot(1, 2, k + 1, projection="polar")
        ax.plot(np.radians(ang), np.maximum(lev, -30), color="tab:blue", label="simulated")
        ax.plot(np.radians(ang), np.full_like(ang, -3.0), "k--", lw=0.8, label="−3 dB")
        if k == 0:
            for a, level_db in [(0, 0), (13, -1), (-13, -1), (25, -4.5), (-25, -4.5)]:
                ax.plot([math.radians(a)], [level_db], "rx")
        else:
            ax.plot([math.radians(-13), math.radians(13)], [-3, -3], "rx", label="thesis ±13°")
        ax.set_thetamin(-60)
        ax.set_thetamax(60)
        ax.set_theta_zero_location("E")
        ax.set_rlim(-30, 2)
        ax.set_rlabel_position(60)
        ax.set_title(f"{title} [dB rel. boresight]\n{note}", fontsize=9)
        ax.legend(loc="lower left", fontsize=7)
    fig.suptitle("Transceiver characteristic, polar (thesis Fig. 6.3); red x: thesis values", y=1.08)
    c.save(fig, out_dir, "beam_polar.png")
