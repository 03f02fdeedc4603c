"""Thesis 6.2.1, Table 6.1 / Fig. 6.8: reflectivity and transmittance of materials.

Setup: sensor aimed at the reference corner reflector 5 m away; a sample large
enough to fill the beam 3 m from the sensor (walls: the reflector behind the
wall); 10 measurements averaged. Read exactly as the thesis's setup measures:
transmittance = reflector response with the sample relative to without it;
reflectivity = response at the sample's range relative to the reference
reflector's response (so "air" reads the background at 3 m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.characterize import common as c

NAME = "materials"
REFLECTOR_RANGE_M = 5.0
SAMPLE_RANGE_M = 3.0
# Half-width of the sample: wider than the ±37.5° ray fan at 3 m.
SAMPLE_HALF_WIDTH_M = 3.0

# Thesis Table 6.1: (transmittance dB, reflectivity dB).
THESIS = {
    "air": (0.000, -5.963),
    "paper": (-0.139, -5.742),
    "polystyrene": (-0.124, -5.993),
    "cloth": (-1.001, -4.331),
    "cardboard": (-2.779, -2.875),
    "glass": (-2.688, -2.768),
    "spruce": (-3.893, -5.073),
    "aluminium": (-6.370, -1.703),
    "ytong": (-6.530, -0.371),
    "brick": (-8.347, -0.558),
}


def _profile(settings: c.Settings, material: str | None, n: int) -> tuple[np.ndarray, np.ndarray]:
    walls = []
    if material is not None and material != "air":
        walls = [c.wall(material, (SAMPLE_RANGE_M, -SAMPLE_HALF_WIDTH_M), (SAMPLE_RANGE_M, SAMPLE_HALF_WIDTH_M))]
    # Optional environment: `settings.overrides["floor"]`, e.g. a rough floor
    # 1.3 m below the tripod {height_m: 0, material: concrete, clutter_db: γ}
    # (docs/characterize.md evaluates it; off by default).
    sc = c.scene(settings, f"materials-{material}", walls=walls, targets=[c.reflector(REFLECTOR_RANGE_M, 0.0)],
                 floor=settings.overrides.get("floor"))
    inst = c.Instrument(sc, c.config(288), seed=settings.seed)
    return inst.range_m, inst.mean_profile(n, 0.0, 0.0, 0.0)


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    n = settings.reps(10, 10)
    rng_m, ref = _profile(settings, None, n)
    ref_level = c.reading(ref, rng_m, REFLECTOR_RANGE_M)
    rows: dict = {}
    profiles: dict = {}
    for name in THESIS:
        rng_m, prof = _profile(settings, name, n)
        profiles[name] = prof
        rows[name] = {
            "transmittance_db": round(float(c.db20(c.reading(prof, rng_m, REFLECTOR_RANGE_M) / ref_level)), 3),
            "reflectivity_db": round(float(c.db20(c.reading(prof, rng_m, SAMPLE_RANGE_M) / ref_level)), 3),
        }
    _plot(rng_m, profiles, ref_level, rows, out_dir)
    worst = max(
        max(abs(rows[k]["transmittance_db"] - t), abs(rows[k]["reflectivity_db"] - r)) for k, (t, r) in THESIS.items()
    )
    return {"materials": rows, "materials_worst_error_db": round(worst, 3)}


def _plot(rng_m, profiles, ref_level, rows, out_dir) -> None:
    plt = c.pyplot()
    fig, axes = plt.subplots(2, 5, figsize=(16, 6.5), sharex=True, sharey=True)
    for ax, (name, prof) in zip(axes.ravel(), profiles.items()):
        ax.plot(rng_m, c.db20(prof / ref_level), color="tab:blue", lw=1.2)
        for x in (SAMPLE_RANGE_M, REFLECTOR_RANGE_M):
            ax.axvline(x, color="tab:orange", lw=1)
        t, r = THESIS[name]
        ax.plot([REFLECTOR_RANGE_M], [t], "kx", ms=7)
        ax.plot([SAMPLE_RANGE_M], [r], "k+", ms=9)
        row = rows[name]
        ax.set_title(f"{name}\nT {row['transmittance_db']:+.1f} (thesis {t:+.1f}), R {row['reflectivity_db']:+.1f} ({r:+.1f}) dB", fontsize=9)
        ax.set_xlim(0, 8)
        ax.set_ylim(-30, 5)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("range [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("response rel. reflector [dB]")
    fig.suptitle("Materials (thesis Fig. 6.8 / Table 6.1): sample at 3 m, reflector at 5 m (orange); "
                 "black: thesis values (x transmittance, + reflectivity)")
    c.save(fig, out_dir, "materials.png")
