"""Thesis 6.3.2, Fig. 6.12–6.13: multipath ghosts.

(a) Sensor aimed at a reinforced concrete ceiling with a corner reflector next
to it: a false target at the path sensor–ceiling–reflector–ceiling–sensor.
(b) Corner (Fig. 6.12, "two returns came from a reference corner reflector"):
a reflector seen directly and, via an oblique metal wall behind it, as its
mirror image. A corner reflector sends the echo back the way it came, so the
ghost path is sensor–wall–reflector–wall–sensor and the ghost sits at the
mirror image: the wall is placed (perpendicular bisector of reflector and
image) so that the image lies inside the beam at a range well clear of the
direct echo and of the wall's own echo.
The figure is how far (in bins) the detected ghost is from the geometric
path-length range.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from radarmap.characterize import common as c

NAME = "multipath"
CEILING_ABOVE_M = 1.3      # ceiling above the sensor
REFLECTOR_SIDE_M = 1.0     # reflector beside the sensor, same height
CORNER_REFLECTOR_M = 3.0
# Where the wall puts the reflector's mirror image: 6 m away, 9.5° off boresight.
CORNER_IMAGE_RANGE_M = 6.0
CORNER_IMAGE_BEARING_DEG = 9.5
CORNER_WALL_HALF_LENGTH_M = 2.5


def corner_wall() -> tuple[tuple[float, float], tuple[float, float]]:
    """End points of the metal wall that mirrors the reflector into the image:
    the perpendicular bisector of the two."""
    refl = np.array([CORNER_REFLECTOR_M, 0.0])
    b = math.radians(CORNER_IMAGE_BEARING_DEG)
    image = CORNER_IMAGE_RANGE_M * np.array([math.cos(b), math.sin(b)])
    mid = (refl + image) / 2
    normal = (image - refl) / np.linalg.norm(image - refl)
    along = np.array([-normal[1], normal[0]])
    a, e = mid - CORNER_WALL_HALF_LENGTH_M * along, mid + CORNER_WALL_HALF_LENGTH_M * along
    return (float(a[0]), float(a[1])), (float(e[0]), float(e[1]))


def _peak_near(axis: np.ndarray, prof: np.ndarray, at_m: float, exclude_m: list[float]) -> float:
    """Range of the strongest local maximum within ±0.6 m of `at_m`, away from the true echoes."""
    ok = np.abs(axis - at_m) <= 0.8
    for e in exclude_m:
        ok &= np.abs(axis - e) > 0.25
    is_peak = np.r_[False, (prof[1:-1] >= prof[:-2]) & (prof[1:-1] >= prof[2:]), False]
    cand = np.where(ok & is_peak)[0]
    if len(cand) == 0:
        return float("nan")
    return float(axis[cand[np.argmax(prof[cand])]])


def ramp_envelope(inst: c.Instrument, n: int, *pose: float, pad: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Mean over measurements and ramps of each whole ramp's zero-padded
    magnitude spectrum: the sinc envelope without the ramp comb, so a peak is
    found to a fraction of a bin (the thesis's "more advanced technique")."""
    cfg = inst.config
    per_ramp = cfg.sweep_duration_s * cfg.sample_rate_hz
    n_ramp = int(per_ramp)
    starts = [int(np.ceil(k * per_ramp - 1e-9)) for k in range(int(cfg.samples // per_ramp))]
    acc = 0.0
    for _ in range(n):
        raw = inst.sim.measure_at(0.0, 0.0, c.SENSOR_HEIGHT_M, *pose).astype(np.float64)
        for s0 in starts:
            seg = raw[s0:s0 + n_ramp]
            acc = acc + np.abs(np.fft.rfft(seg - seg.mean(), n_ramp * pad))
    freq = np.fft.rfftfreq(n_ramp * pad, 1.0 / cfg.sample_rate_hz)
    return freq * cfg.range_per_beat_hz_m, acc / (n * len(starts))


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    n = settings.reps(10, 3)
    z = c.SENSOR_HEIGHT_M
    # (a) ceiling ghost: sensor tilted 90° up.
    sc = c.scene(settings, "multipath-ceiling", targets=[c.reflector(REFLECTOR_SIDE_M, 0.0)],
                 ceiling={"height_m": z + CEILING_ABOVE_M, "material": "concrete"})
    inst = c.Instrument(sc, c.config(288), settings.seed)
    axis, pa = ramp_envelope(inst, n, 0.0, math.pi / 2)
    ghost_a = math.hypot(REFLECTOR_SIDE_M, 2 * CEILING_ABOVE_M)
    est_a = _peak_near(axis, pa, ghost_a, [CEILING_ABOVE_M])
    # (b) corner: reflector in front of an oblique metal wall.
    wall_a, wall_b = corner_wall()
    sc = c.scene(settings, "multipath-corner", targets=[c.reflector(CORNER_REFLECTOR_M, 0.0)],
                 walls=[c.wall("metal", wall_a, wall_b)])
    inst_b = c.Instrument(sc, c.config(288), settings.seed)
    _, pb = ramp_envelope(inst_b, n, 0.0, 0.0)
    ghost_b = CORNER_IMAGE_RANGE_M
    est_b = _peak_near(axis, pb, ghost_b, [CORNER_REFLECTOR_M])
    # Controls: each setup without the element only the ghost path needs (the
    # reflector beside the sensor; the metal wall). A ghost is only a ghost if
    # that element creates it — not a sidelobe of the true echo.
    sc = c.scene(settings, "multipath-ceiling-control",
                 ceiling={"height_m": z + CEILING_ABOVE_M, "material": "concrete"})
    _, pa0 = ramp_envelope(c.Instrument(sc, c.config(288), settings.seed), n, 0.0, math.pi / 2)
    sc = c.scene(settings, "multipath-corner-control", targets=[c.reflector(CORNER_REFLECTOR_M, 0.0)])
    _, pb0 = ramp_envelope(c.Instrument(sc, c.config(288), settings.seed), n, 0.0, 0.0)
    gain_a = _gain_db(axis, pa, pa0, est_a)
    gain_b = _gain_db(axis, pb, pb0, est_b)
    bin_m = inst.range_m[1]
    err_a = abs(est_a - ghost_a) / bin_m
    err_b = abs(est_b - ghost_b) / bin_m
    _plot(axis, pa, ghost_a, est_a, pb, ghost_b, est_b, out_dir)
    worst = max(err_a, err_b)
    return {
        "ghost_range_error_bins": round(float(worst), 2) if math.isfinite(worst) else None,
        "ghost_ceiling_range_m": round(est_a, 3), "ghost_ceiling_expected_m": round(ghost_a, 3),
        "ghost_corner_range_m": round(est_b, 3), "ghost_corner_expected_m": round(ghost_b, 3),
        # How much stronger the response at the ghost is with the ghost-making
        # element than without (≥ 3 dB: a real ghost, not a sidelobe).
        "ghost_ceiling_gain_db": round(float(gain_a), 1),
        "ghost_corner_gain_db": round(float(gain_b), 1),
    }


def _gain_db(axis: np.ndarray, with_mirror: np.ndarray, without: np.ndarray, at_m: float) -> float:
    """Envelope with the mirror over the envelope without, at `at_m` (dB; the
    experiment scenes hold the AGC at a fixed gain, so levels compare directly)."""
    if not math.isfinite(at_m):
        return float("nan")
    a = np.interp(at_m, axis, with_mirror)
    b = np.interp(at_m, axis, without)
    return float(c.db20(a / max(b, 1e-12)))


def _plot(axis, pa, ga, ea, pb, gb, eb, out_dir) -> None:
    plt = c.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, p, g, e, title, truth in [
        (axes[0], pa, ga, ea, "Ceiling ghost (thesis Fig. 6.13): sensor aimed up at concrete, reflector beside it",
         [(CEILING_ABOVE_M, "ceiling")]),
        (axes[1], pb, gb, eb, "Corner (thesis Fig. 6.12): reflector in front of an oblique metal wall",
         [(CORNER_REFLECTOR_M, "reflector")]),
    ]:
        ax.plot(axis, c.db20(p / p.max()), color="tab:blue")
        for x, lab in truth:
            ax.axvline(x, color="tab:green", lw=1.2, label=f"true target ({lab})")
        ax.axvline(g, color="tab:red", ls="--", label=f"geometric ghost path {g:.2f} m")
        ax.plot([e], [c.db20(np.interp(e, axis, p) / p.max())], "kv", label=f"detected ghost {e:.2f} m")
        ax.set_xlim(0, 8)
        ax.set_ylim(-50, 3)
        ax.set_xlabel("range [m]")
        ax.set_ylabel("response rel. max [dB]")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    c.save(fig, out_dir, "multipath.png")
