"""Thesis 6.1.2, Fig. 6.4–6.7: range accuracy with the max-response detector.

A strong target (1 mm aluminium sheet) in front of the sensor, which moves
away in 1 cm steps, 10 measurements each, with 384 (4 ramps) and 288 samples
(3 ramps). The estimate is the range of the bin with the highest mean response;
errors count only beyond 0.9 m (the 1 kHz high-pass).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.characterize import common as c

NAME = "range-accuracy"
MIN_RANGE_M = 0.9
SHEET_X_M = 6.0
SHEET_HALF_WIDTH_M = 0.5
THESIS = {"bin_m": 0.20, "error_mean_m": 0.035, "error_std_m": 0.194}


def sweep(settings: c.Settings, samples: int, ranges_m: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(true ranges, mean profiles) for the sensor at SHEET_X_M − range."""
    sheet = c.wall("aluminium", (SHEET_X_M, -SHEET_HALF_WIDTH_M), (SHEET_X_M, SHEET_HALF_WIDTH_M))
    inst = c.Instrument(c.scene(settings, f"range-{samples}", walls=[sheet], fixed_gain=False), c.config(samples), settings.seed)
    profs = np.stack([inst.mean_profile(n, SHEET_X_M - r, 0.0, 0.0) for r in ranges_m])
    return inst.range_m, profs


def run(settings: c.Settings, out_dir: Path | None) -> dict:
    step = 0.05 if settings.quick else 0.01
    n = settings.reps(10, 2)
    true_m = np.arange(0.5, 5.0 + 1e-9, step)
    out: dict = {}
    data = {}
    for samples in (384, 288):
        axis, profs = sweep(settings, samples, true_m, n)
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
    _plot(true_m, data, err, out, out_dir)
    return out


def _plot(true_m, data, err, out, out_dir) -> None:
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
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.hist(err, bins=np.arange(-0.5, 0.51, 0.04), color="tab:blue", alpha=0.8, label="simulated")
    ax.axvline(err.mean(), color="tab:blue", lw=2, label=f"mean {err.mean():+.3f} m, std {err.std():.3f} m")
    ax.axvline(THESIS["error_mean_m"], color="k", ls="--", label="thesis mean +0.035 m, std 0.194 m")
    ax.set_xlabel("estimate − true range [m]")
    ax.set_ylabel("count")
    ax.set_title("Measurement error, 288 samples, ranges > 0.9 m (thesis Fig. 6.6)")
    ax.legend(fontsize=8)
    c.save(fig, out_dir, "range_error_hist.png")
    axis, _, est = data[288]
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(true_m, est, ".", ms=3, label="estimate (288 samples)")
    ax.plot(true_m, true_m, "k-", lw=1, label="true")
    ax.set_xticks(axis[axis <= 5.2], minor=True)
    ax.set_yticks(axis[axis <= 5.2], minor=True)
    ax.grid(which="minor", alpha=0.25)
    ax.set_xlabel("true range [m]")
    ax.set_ylabel("estimated range [m]")
    ax.set_title("Estimated vs true range; grid = range bins (thesis Fig. 6.7)")
    ax.legend()
    c.save(fig, out_dir, "range_estimate.png")
