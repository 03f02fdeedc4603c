"""Signal processing for Python callers: range profiles, detectors, triangle sweeps.

A thin facade over the Rust core (radarmap._core); see docs/processing.md.

    prof = range_profile(raw, config)
    det = detect(prof, config, method="os-cfar", pfa=1e-3)
    det.range_m, det.threshold            # detections, per-bin threshold to draw
    tri = triangle_range_rate(raw, config) # range and range rate (+ receding)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radarmap import _core
from radarmap._core import SensorConfig

METHODS = ("max-response", "fixed", "ca-cfar", "os-cfar")


@dataclass(frozen=True)
class Detections:
    """Targets found in one profile (parallel arrays, one entry per detection)
    and the threshold the detector applied per profile bin (amplitude units,
    NaN where the detector did not search)."""

    bin: np.ndarray
    bin_frac: np.ndarray
    range_m: np.ndarray
    amplitude: np.ndarray
    detection_threshold: np.ndarray
    threshold: np.ndarray
    method: str

    def __len__(self) -> int:
        return int(self.bin.shape[0])


@dataclass(frozen=True)
class TriangleResult:
    """Strongest target of each triangle block: true range (mean of the ramps),
    range rate (positive receding) and the apparent range on each ramp. NaN
    where nothing was found."""

    range_m: np.ndarray
    range_rate_mps: np.ndarray
    up_range_m: np.ndarray
    down_range_m: np.ndarray


def range_profile(raw: np.ndarray, config: SensorConfig) -> np.ndarray:
    """Range profile (float32, n_bins) of one int16 block, or (n, n_bins) of (n, samples)."""
    raw = np.ascontiguousarray(raw, dtype=np.int16)
    if raw.ndim == 1:
        return _core.range_profile(config, raw)
    return _core.range_profiles(config, raw)


def detect(
    profile: np.ndarray,
    config: SensorConfig | None = None,
    method: str = "os-cfar",
    pfa: float = 1e-3,
    *,
    guard_cells: int = 2,
    training_cells: int = 8,
    rank_fraction: float = 0.75,
    threshold: float | None = None,
    range_bin_m: float | None = None,
    min_range_m: float | None = None,
    max_range_m: float | None = None,
    peaks_only: bool = True,
    interpolation: str = "gaussian",
) -> Detections:
    """Detect targets in one range profile.

    method: "max-response" (the thesis's strongest bin), "fixed" (needs
    `threshold` in amplitude units), "ca-cfar" or "os-cfar" (α derived from
    `pfa` for exponential noise power). The searched window defaults to the
    config's [min_range_m, max_range_m]; without a config give `range_bin_m`.
    interpolation: "gaussian" (= parabola on dB), "parabolic" (linear) or "none".
    """
    prof = np.ascontiguousarray(profile, dtype=np.float32)
    if prof.ndim != 1:
        raise ValueError(f"profile: shape {prof.shape} is invalid (expected one profile, 1-D)")
    d = _core.detect(
        prof,
        config,
        method=method,
        pfa=pfa,
        guard_cells=guard_cells,
        training_cells=training_cells,
        rank_fraction=rank_fraction,
        threshold=threshold,
        range_bin_m=range_bin_m,
        min_range_m=min_range_m,
        max_range_m=max_range_m,
        peaks_only=peaks_only,
        interpolation=interpolation,
    )
    return Detections(method=method, **d)


def cfar_alpha(method: str, n_training: int, pfa: float, rank_fraction: float = 0.75) -> float:
    """CFAR power scale α for `n_training` cells at design `pfa`."""
    return _core.cfar_alpha(method, n_training, pfa, rank_fraction)


def interpolate_peak(profile: np.ndarray, bin: int, interpolation: str = "gaussian") -> tuple[float, float]:
    """(offset in bins within ±0.5, peak amplitude) of the peak at `bin`."""
    return _core.interpolate_peak_bin(np.ascontiguousarray(profile, dtype=np.float32), int(bin), interpolation)


def ramp_mean_profile(raw: np.ndarray, config: SensorConfig, *, padding: int = 4,
                      window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """(range_m, profile) from the mean of the whole ramps' magnitude spectra of a
    saw block (1-D) or blocks (n, samples). Every ramp restarts the sweep, so the
    block spectrum is a comb of lines 1/T apart and its peak can sit up to 1.5
    bins off the target; this profile's peak does not (docs/processing.md)."""
    raw = np.ascontiguousarray(raw, dtype=np.int16)
    blocks = raw.reshape(1, -1) if raw.ndim == 1 else raw
    prof, bin_m = _core.ramp_mean_profiles(config, blocks, padding=padding, window=window)
    range_m = (np.arange(prof.shape[1]) * bin_m).astype(np.float32)
    return range_m, (prof[0] if raw.ndim == 1 else prof)


def triangle_ramps(config: SensorConfig) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """Sample ranges [(start, stop)] of the whole rising and falling ramps."""
    return _core.triangle_ramps(config)


def triangle_profiles(
    raw: np.ndarray, config: SensorConfig, *, padding: int = 16, window: str = "hann", combine: str = "concatenate"
) -> dict:
    """Profiles of the rising ("up") and falling ("down") ramps of one block,
    with their bin sizes "up_range_bin_m" / "down_range_bin_m"."""
    return _core.triangle_profiles(
        config, np.ascontiguousarray(raw, dtype=np.int16), padding=padding, window=window, combine=combine
    )


def triangle_range_rate(
    raw: np.ndarray,
    config: SensorConfig,
    *,
    padding: int = 16,
    window: str = "hann",
    combine: str = "concatenate",
    min_range_m: float | None = None,
    max_range_m: float | None = None,
    interpolation: str = "gaussian",
) -> TriangleResult:
    """Range and range rate of the strongest target of one block (arrays of
    length 1) or of each row of (n, samples). Needs pattern "triangle".
    combine: "concatenate" whole ramps (server behaviour) or "mean" of the
    per-ramp magnitudes (no stripes when a block holds several ramps)."""
    raw = np.ascontiguousarray(raw, dtype=np.int16)
    blocks = raw.reshape(1, -1) if raw.ndim == 1 else raw
    d = _core.triangle_range_rate(
        config,
        blocks,
        padding=padding,
        window=window,
        combine=combine,
        min_range_m=min_range_m,
        max_range_m=max_range_m,
        interpolation=interpolation,
    )
    return TriangleResult(**d)
