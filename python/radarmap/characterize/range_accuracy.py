"""Thesis 6.1.2, Fig. 6.4–6.7: range accuracy with the max-response detector.

A strong target (1 mm aluminium sheet) in front of the sensor, which moves
away in 1 cm steps, 10 measurements each, with 384 (4 ramps) and 288 samples
(3 ramps). The estimate is the range of the bin with the highest mean response;
errors count only beyond 0.9 m (the 1 kHz high-pass).

The arc-carving front end (`radarmap._core.detect_targets_raw`, default
parameters) is measured on the same raw IF blocks (288 samples):
`error_mean_m_detector` / `error_std_m_detector` pool the per-block estimates
(the range of each block's strongest detection, max amplitude; every
repetition counts, not their average: the mapper integrates single blocks),
over the same ranges > 0.9 m. Its own search window applies (from
`config.min_range_m`), not the max-bin 0.9 m cut. A block without detection
has no estimate and is counted in `detector_blocks_without_target`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap._core import detect_targets_raw
from radarmap.characterize import common as c
from radarmap.processing import range_profile

NAME = "range-accuracy"
MIN_RANGE_M = 0.9
SHEET_X_M = 6.0
SHEET_HALF_WIDTH_M = 0.5
THESIS = {"bin_m": 0.20, "error_mean_m": 0.035, "error_std_m": 0.194}


def sweep(settings: c.Settings, samples: int, ranges_m: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(range axis, mean profiles) for the sensor at SHEET_X_M − range."""
    axis, profs, _ = sweep_detect(settings, samples, ranges_m, n, detect=False)
    return axis, profs


def sweep_detect(settings: c.Settings, samples: int, ranges_m: np.ndarray, n: int,
                 detect: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(range axis, mean profiles, detector estimates (len(ranges_m), n) or None):
    the profiles are those of `Instrument.mean_profile`; the detector reads the
    same raw IF blocks, one estimate per block (NaN without a detection)."""
    sheet = c.wall("aluminium", (SHEET_X_M, -SHEET_HALF_WIDTH_M), (SHEET_X_M, SHEET_HALF_WIDTH_M))
    inst = c.Instrument(c.scene(settings, f"range-{samples}", walls=[sheet], fixed_gain=False), c.config(samples), settings.seed)
    profs, est = [], []
    for r in ranges_m:
        raw = np.stack([inst.sim.measure_at(SHEET_X_M - r, 0.0, c.SENSOR_HEIGHT_M, 0.0, 0.0, 0.0) for _ in range(n)])
        profs.append(range_profile(raw, inst.config).astype(np.float64).mean(axis=0))
        if detect:
            est.append(strongest_range_m(inst.config, raw))
    return inst.range_m, np.stack(profs), (np.stack(est) if detect else None)


def strongest_range_m(cfg, raw: np.ndarray) -> np.ndarray:
    """Range of the strongest (max amplitude) detection of each raw IF block; NaN if none."""
    d = detect_targets_raw(cfg, np.ascontiguousarray(raw, dtype=np.int16))
    off, amp, rng = d["offsets"], d["amplitude"], d["range_m"]
    out = np.full(len(off) - 1, np.nan)
    for i in range(len(out)):
        if off[i + 1] > off[i]:
            out[i] = rng[off[i] + int(np.argmax(amp[off[i]:off[i + 1]]))]
    return out


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    step = 0.05 if settings.quick else 0.01
    n = settings.reps(10, 2)
    true_m = np.arange(0.5, 5.0 + 1e-9, step)
    out: dict = {}
    data = {}
    det = None
    for samples in (384, 288):
        axis, profs, d = sweep_detect(settings, samples, true_m, n, detect=samples == 288)
        if d is not None:
            det = d
        lo = int(np.searchsorted(axis, MIN_RANGE_M))
        est = axis[lo + np.argmax(profs[:, lo:], axis=1)]
        data[samples] = (axis, profs, est)
        used = set(np.round(est[true_m > MIN_RANGE_M] / axis[1]).astype(int))
        span = [k for k in range(int(np.ceil(MIN_RANGE_M / axis[1])), int(true_m.max() / axis[1]) + 1)]
        out[f"unused_bins_{samples}"] = round(1.0 - len(used & set(span)) / len(span), 3)
    axis, profs, est = data[288]
    sel = true_m > MIN_RANGE_M
    err = est[sel] - true_m[sel]
    out.update(bin_m=round(float(axis[1]), 4), error_mean_m=round(float(err.mean()), 4), error_std_m=round(float(err.std()), 4))
    det_err = (det[sel] - true_m[sel, None]).ravel()  # pooled: every block of every position
    missing = int(np.isnan(det_err).sum())
    det_err = det_err[~np.isnan(det_err)]
    ok = det_err.size > 0
    out.update(error_mean_m_detector=round(float(det_err.mean()), 4) if ok else None,
               error_std_m_detector=round(float(det_err.std()), 4) if ok else None,
               detector_blocks_without_target=missing)
    _plot(true_m, data, err, det, det_err, out, out_dir)
    return out


def _plot(true_m, data, err, det, det_err, out, out_dir) -> None:
    plt = c.pyplot()
    for samples, fig_no in ((384, "6.4"), (288, "6.5")):
        axis, profs, _ = data[samples]
        fig, ax = plt.subplots(figsize=(7, 5.5))
        im = ax.pcolormesh(axis, true_m, profs / profs.max(), shading="nearest", cmap="viridis")
        ax.plot(true_m, true_m, "k-", lw=1, label="true range")
        ax.set_xlim(0, 6)
        ax.set_xlabel("range bin [m]")
        ax.set_ylabel("true range [m]")
        fig.colorbar(im, ax=ax, label="response / max")
        ax.set_title(f"Responses for target at known range, {samples} samples (thesis Fig. {fig_no})\n"
                     f"unused bins: {100 * out[f'unused_bins_{samples}']:.0f} %")
        ax.legend(loc="upper left")
        c.save(fig, out_dir, f"range_waterfall_{samples}.png")
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax.hist(err, bins=np.arange(-0.5, 0.51, 0.04), color="tab:blue", alpha=0.8, label="simulated")
    ax.axvline(err.mean(), color="tab:blue", lw=2, label=f"mean {err.mean():+.3f} m, std {err.std():.3f} m")
    ax.axvline(THESIS["error_mean_m"], color="k", ls="--", label="thesis mean +0.035 m, std 0.194 m")
    ax.set_xlabel("estimate − true range [m]")
    ax.set_ylabel("count (positions)")
    ax.set_title("Max-bin error, 288 samples, ranges > 0.9 m (thesis Fig. 6.6)")
    ax.legend(fontsize=8)
    lim = max(0.05, float(np.abs(det_err).max()) + 0.005) if det_err.size else 0.05
    ax2.hist(det_err, bins=np.arange(-lim, lim + 1e-9, 0.005), color="tab:red", alpha=0.8, label="detector")
    if det_err.size:
        ax2.axvline(det_err.mean(), color="tab:red", lw=2,
                    label=f"mean {det_err.mean():+.4f} m, std {det_err.std():.4f} m")
    for x in (-0.03, 0.03):
        ax2.axvline(x, color="k", ls=":", lw=1, label="target |mean| ≤ 0.03 m" if x < 0 else None)
    ax2.set_yscale("log")
    ax2.set_xlabel("estimate − true range [m]")
    ax2.set_ylabel("count (blocks, all repetitions)")
    ax2.set_title(f"Detector (strongest target per block), {det.shape[1]} blocks/position")
    ax2.legend(fontsize=8)
    c.save(fig, out_dir, "range_error_hist.png")
    axis, _, est = data[288]
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(true_m, est, ".", ms=3, label="max-bin estimate (288 samples)")
    ax.plot(true_m, np.nanmean(det, axis=1), "-", color="tab:red", lw=1, label="detector (mean of the blocks)")
    ax.plot(true_m, true_m, "k-", lw=1, label="true")
    ax.set_xticks(axis[axis <= 5.2], minor=True)
    ax.set_yticks(axis[axis <= 5.2], minor=True)
    ax.grid(which="minor", alpha=0.25)
    ax.set_xlabel("true range [m]")
    ax.set_ylabel("estimated range [m]")
    ax.set_title("Estimated vs true range; grid = range bins (thesis Fig. 6.7)")
    ax.legend()
    c.save(fig, out_dir, "range_estimate.png")
