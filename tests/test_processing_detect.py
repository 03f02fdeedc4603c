"""Detectors and triangle processing through the Python facade (synthetic signals)."""

import numpy as np
import pytest
from radarmap import SensorConfig
from radarmap import processing as P

C = 299_792_458.0


def tone_block(cfg, range_m, amp=800.0, noise=5.0, seed=0):
    rng = np.random.default_rng(seed)
    n = np.arange(cfg.samples)
    f = range_m / cfg.range_per_beat_hz_m
    x = amp * np.cos(2 * np.pi * f * n / cfg.sample_rate_hz) + rng.normal(0, noise, cfg.samples)
    return np.clip(np.round(x), -2048, 2047).astype(np.int16)


def triangle_block(cfg, range_m, rate_mps, amp=800.0, noise=4.0, seed=0):
    """Beat phase 2π f_tx(t) 2R(t)/c with f_tx rising on even ramps, falling on odd."""
    rng = np.random.default_rng(seed)
    t = np.arange(cfg.samples) / cfg.sample_rate_hz
    ramp = np.floor(t / cfg.sweep_duration_s)
    x = t / cfg.sweep_duration_s - ramp
    bw = cfg.bw_mhz * 1e6
    f_tx = np.where(ramp % 2 == 0, cfg.start_frequency_hz + bw * x, cfg.start_frequency_hz + bw * (1 - x))
    tau = 2 * (range_m + rate_mps * t) / C
    sig = amp * np.cos(2 * np.pi * f_tx * tau) + rng.normal(0, noise, cfg.samples)
    return np.clip(np.round(sig), -2048, 2047).astype(np.int16)


@pytest.mark.parametrize("method", ["max-response", "ca-cfar", "os-cfar"])
def test_detectors_find_a_tone_and_return_a_threshold_per_bin(method):
    cfg = SensorConfig()
    prof = P.range_profile(tone_block(cfg, 6.0), cfg)
    d = P.detect(prof, cfg, method=method, pfa=1e-4)
    assert d.threshold.shape == prof.shape
    assert np.isnan(d.threshold[0])  # bin 0 is below the high-pass edge: not searched
    best = np.argmax(d.amplitude)
    assert abs(d.range_m[best] - 6.0) < 0.1
    assert len(d) <= 3


def test_fixed_threshold_needs_a_level_and_bad_names_are_one_line_errors():
    cfg = SensorConfig()
    prof = P.range_profile(tone_block(cfg, 6.0), cfg)
    assert len(P.detect(prof, cfg, method="fixed", threshold=100.0)) >= 1
    with pytest.raises(ValueError, match="threshold"):
        P.detect(prof, cfg, method="fixed")
    with pytest.raises(ValueError, match="method: 'nope'"):
        P.detect(prof, cfg, method="nope")
    with pytest.raises(ValueError, match="pfa"):
        P.detect(prof, cfg, method="ca-cfar", pfa=2.0)
    with pytest.raises(ValueError, match="range_bin_m"):
        P.detect(prof)


def test_cfar_false_alarm_rate_on_rayleigh_noise():
    rng = np.random.default_rng(1)
    pfa, hits, tested = 1e-2, 0, 0
    for _ in range(200):
        prof = np.abs(rng.normal(size=256) + 1j * rng.normal(size=256)).astype(np.float32)
        d = P.detect(prof, None, method="ca-cfar", pfa=pfa, range_bin_m=1.0, peaks_only=False, training_cells=10)
        hits += len(d)
        tested += np.isfinite(d.threshold).sum()
    assert pfa / 2 < hits / tested < pfa * 2


def test_alpha_values():
    n, pfa = 16, 1e-3
    assert P.cfar_alpha("ca-cfar", n, pfa) == pytest.approx(n * (pfa ** (-1 / n) - 1))
    assert P.cfar_alpha("os-cfar", n, pfa) > 0


@pytest.mark.parametrize("rate", [1.0, -1.0, 0.0, 2.0])
def test_triangle_recovers_range_and_rate(rate):
    cfg = SensorConfig(pattern="triangle")
    res = P.triangle_range_rate(triangle_block(cfg, 7.0, rate), cfg)
    assert res.range_m[0] == pytest.approx(7.0, abs=0.05)
    assert res.range_rate_mps[0] == pytest.approx(rate, abs=0.1)
    if rate < 0:  # approaching: closer on the rising ramp
        assert res.up_range_m[0] < res.down_range_m[0]


def test_triangle_batch_and_profiles():
    cfg = SensorConfig(pattern="triangle")
    blocks = np.stack([triangle_block(cfg, r, 0.5, seed=i) for i, r in enumerate([3.0, 9.0, 15.0])])
    res = P.triangle_range_rate(blocks, cfg)
    np.testing.assert_allclose(res.range_m, [3.0, 9.0, 15.0], atol=0.06)
    prof = P.triangle_profiles(blocks[0], cfg)
    assert prof["up"].dtype == np.float32 and prof["up_range_bin_m"] > 0
    with pytest.raises(ValueError, match="pattern"):
        P.triangle_range_rate(blocks, SensorConfig())


def test_interpolate_peak_offset():
    cfg = SensorConfig(window="hann")
    prof = P.range_profile(tone_block(cfg, 30.3 * cfg.range_bin_m, noise=0.0), cfg)
    delta, amp = P.interpolate_peak(prof, 30)
    assert delta == pytest.approx(0.3, abs=0.06)
    assert amp >= prof[30]
