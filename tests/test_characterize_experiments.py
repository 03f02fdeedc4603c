"""`radarmap characterize` experiments at reduced size (--quick): each thesis figure."""


from radarmap.characterize import EXPERIMENTS
from radarmap.characterize.common import Settings
from radarmap.characterize.materials import THESIS as TABLE_6_1

QUICK = Settings(quick=True)


def test_beam_width_and_vertical_sidelobes():
    r = EXPERIMENTS["beam"](QUICK, None)
    assert abs(r["beamwidth_deg"] - 26) <= 2
    assert abs(r["sidelobe1_db"] + 1) <= 1
    assert -6 <= r["sidelobe2_db"] <= -3


def test_range_accuracy_bins_error_and_stripes():
    r = EXPERIMENTS["range-accuracy"](QUICK, None)
    assert abs(r["bin_m"] - 0.2) <= 0.01
    assert abs(r["error_mean_m"]) <= 0.06
    assert 0.10 <= r["error_std_m"] <= 0.30
    assert r["unused_bins_384"] > r["unused_bins_288"]
    # The arc-carving front end on the same raw IF: sub-bin, so far tighter than the max bin.
    assert {"error_mean_m_detector", "error_std_m_detector"} <= set(r)
    assert r["detector_blocks_without_target"] == 0
    assert abs(r["error_mean_m_detector"]) <= 0.03
    assert r["error_std_m_detector"] < r["error_std_m"]


def test_materials_transmittance_of_transmissive_samples():
    m = EXPERIMENTS["materials"](QUICK, None)["materials"]
    assert set(m) == set(TABLE_6_1)
    for name in ("paper", "polystyrene", "cloth", "cardboard", "glass", "spruce"):
        assert abs(m[name]["transmittance_db"] - TABLE_6_1[name][0]) <= 1, name
    for name in ("cardboard", "glass", "aluminium"):
        assert abs(m[name]["reflectivity_db"] - TABLE_6_1[name][1]) <= 1.5, name
    # Opaque walls hide the reflector; strong reflectors beat weak ones.
    assert m["brick"]["transmittance_db"] < -20 and m["aluminium"]["transmittance_db"] < -20
    assert m["brick"]["reflectivity_db"] > m["glass"]["reflectivity_db"] > m["paper"]["reflectivity_db"]


def test_incidence_visibility_and_diffuse():
    r = EXPERIMENTS["incidence"](QUICK, None)
    for m, want in (("brick", 26), ("ytong", 26), ("glass", 18)):
        assert abs(r["visibility_deg"][m] - want) <= 3.5, (m, r)
    assert r["diffuse_db"]["glass"] < min(r["diffuse_db"]["brick"], r["diffuse_db"]["ytong"])


def test_interference_period_is_half_a_wavelength():
    assert 6.0 <= EXPERIMENTS["interference"](QUICK, None)["period_mm"] <= 7.0


def test_multipath_ghost_at_geometric_path_length():
    r = EXPERIMENTS["multipath"](QUICK, None)
    assert r["ghost_range_error_bins"] is not None and r["ghost_range_error_bins"] <= 1
    # Each ghost is made by the element only its path needs (the reflector
    # beside the sensor; the metal wall behind the reflector), not a sidelobe of
    # a true echo: with that element the response there at least doubles.
    assert r["ghost_ceiling_gain_db"] >= 3.0, r
    assert r["ghost_corner_gain_db"] >= 3.0, r


def test_doppler_shift_and_triangle_speed():
    r = EXPERIMENTS["doppler"](QUICK, None)
    assert abs(r["shift_m_per_mps"] - 0.12) <= 0.02
    assert r["triangle_speed_error_mps"] <= 0.1
