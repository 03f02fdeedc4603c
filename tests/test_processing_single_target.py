"""A single point target at random ranges is found where it is (issue 2)."""

import numpy as np
import pytest
from radarmap import SensorConfig
from radarmap.processing import detect, ramp_mean_profile, range_profile
from radarmap.sim import Simulator, load_scene


def _single_target(range_m: float):
    return load_scene({"targets": [{"kind": "corner_reflector", "position": [range_m, 0.0], "rcs_dbsm": 20}]})


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_single_target_at_random_range_is_found_within_one_bin(seed):
    """Table 4.1 settings; max response over the ramp-mean profile."""
    rng = np.random.default_rng(100 + seed)
    config = SensorConfig()
    for range_m in rng.uniform(1.0, 20.0, 8):
        sim = Simulator(_single_target(float(range_m)), seed=seed)
        raw = sim.measure_at(0.0, 0.0, 0.5, 0.0)
        r_axis, prof = ramp_mean_profile(raw, config)
        det = detect(prof, config, method="max-response", range_bin_m=float(r_axis[1]), interpolation="none")
        assert len(det) == 1
        assert abs(det.range_m[0] - range_m) <= config.range_bin_m, (range_m, det.range_m[0])


def test_block_profile_peak_snaps_to_the_ramp_comb():
    """The block FFT of several restarting ramps is a comb 1/T apart: its peak
    stays within half a comb spacing (1.5 bins) but not always within one bin —
    the thesis's 'stripey' bins. This is why ramp_mean_profile exists."""
    config = SensorConfig()
    errors = []
    for range_m in np.linspace(2.0, 12.0, 41):
        raw = Simulator(_single_target(float(range_m)), seed=1).measure_at(0.0, 0.0, 0.5, 0.0)
        prof = range_profile(raw, config)
        k = int(np.argmax(prof[5:])) + 5
        errors.append(abs(k * config.range_bin_m - range_m))
    errors = np.asarray(errors)
    assert errors.max() <= 1.5 * config.range_bin_m + 0.02
    assert (errors > config.range_bin_m).any()
