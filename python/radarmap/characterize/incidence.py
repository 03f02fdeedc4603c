"""Thesis 6.2.2, Fig. 6.10: specular and diffuse reflection vs incidence angle.

Brick, YTONG and window glass 2 m away, seen from −50°…50° (1° steps inside
±30°, 5° outside), always aimed at the same spot, 10 measurements each. The
visibility angle is the −3 dB width of the return; the diffuse level is the
mean return outside ±35°.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from radarmap.characterize import common as c

NAME = "incidence"
DISTANCE_M = 2.0
MATERIALS = ("brick", "ytong", "glass")
THESIS_VISIBILITY_DEG = {"brick": 26.0, "ytong": 26.0, "glass": 18.0}
THESIS_DIFFUSE_DB = -4.0  # walls; glass "virtually non-existent"
DIFFUSE_BEYOND_DEG = 35.0


def angles_deg(quick: bool) -> np.ndarray:
    inner = np.arange(-30, 31, 2 if quick else 1)
    outer = np.array([-50, -45, -40, -35, 35, 40, 45, 50])
    return np.sort(np.concatenate([inner, outer])).astype(float)


def curve(settings: c.Settings, material: str, psi_deg: np.ndarray, n: int) -> np.ndarray:
    """Return (dB relative to the maximum) at each incidence angle."""
    sc = c.scene(settings, f"incidence-{material}", walls=[c.wall(material, (DISTANCE_M, -20.0), (DISTANCE_M, 20.0))])
    inst = c.Instrument(sc, c.config(288), settings.seed)
    lev = []
    for p in psi_deg:
        a = math.radians(p)
        # On an arc around the spot (DISTANCE_M, 0), aimed at it.
        prof = inst.mean_profile(n, DISTANCE_M - DISTANCE_M * math.cos(a), -DISTANCE_M * math.sin(a), a)
        lev.append(c.reading(prof, inst.range_m, DISTANCE_M))
    db = c.db20(np.array(lev))
    return db - db.max()


def _smooth_db(v_db: np.ndarray, k: int = 5) -> np.ndarray:
    p = 10 ** (np.asarray(v_db) / 10)
    pad = np.pad(p, k // 2, mode="edge")
    return 10 * np.log10(np.convolve(pad, np.ones(k) / k, mode="valid"))


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    psi = angles_deg(settings.quick)
    n = settings.reps(10, 2)
    curves = {m: curve(settings, m, psi, n) for m in MATERIALS}
    far = np.abs(psi) >= DIFFUSE_BEYOND_DEG
    # The diffuse part speckles from angle to angle; read the width off a
    # 5-point running mean in power, as one reads a curve through the scatter.
    vis = {m: round(c.half_power_width_deg(psi, _smooth_db(v)), 2) for m, v in curves.items()}
    diffuse = {m: round(float(c.db20(np.mean(10 ** (v[far] / 20)))), 2) for m, v in curves.items()}
    _plot(psi, curves, vis, diffuse, out_dir)
    return {"visibility_deg": vis, "diffuse_db": diffuse}


def _plot(psi, curves, vis, diffuse, out_dir) -> None:
    plt = c.pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    colors = {"brick": "tab:red", "ytong": "tab:gray", "glass": "tab:cyan"}
    for m, v in curves.items():
        ax.plot(psi, v, "-o", ms=2.5, color=colors[m],
                label=f"{m}: visibility {vis[m]:.0f}° (thesis {THESIS_VISIBILITY_DEG[m]:.0f}°), diffuse {diffuse[m]:.1f} dB")
    ax.axhline(-3, color="k", ls="--", lw=0.8, label="−3 dB")
    ax.axhline(THESIS_DIFFUSE_DB, color="tab:red", ls=":", lw=1, label="thesis wall diffuse level −4 dB")
    for w in (13, 9):
        ax.axvline(-w, color="k", lw=0.4, alpha=0.4)
        ax.axvline(w, color="k", lw=0.4, alpha=0.4)
    ax.set_xlabel("incidence angle [deg]")
    ax.set_ylabel("return rel. maximum [dB]")
    ax.set_ylim(-40, 2)
    ax.set_title(f"Reflection vs incidence, walls {DISTANCE_M:.0f} m away (thesis Fig. 6.10)\nthin lines: thesis half-widths ±13° (walls), ±9° (glass)")
    ax.legend(fontsize=7, loc="lower center")
    ax.grid(alpha=0.3)
    c.save(fig, out_dir, "incidence.png")
