"""Geometric truths of the Python Mapper front (thesis and bayes in Rust)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.mapping import Mapper, default_params
from test_map_helpers import RANGE_M, measurement, profile


def p_at(m: Mapper, x: float, y: float) -> float | None:
    """p(O) of the cell containing world (x, y); None when unknown."""
    layers = m.layers()
    ox, oy = m.origin_xy_m
    col = int(math.floor((x - ox) / m.resolution_m))
    row = int(math.floor((y - oy) / m.resolution_m))
    occ, known = layers["occupancy"], layers["known"]
    if not (0 <= row < occ.shape[0] and 0 <= col < occ.shape[1]) or not known[row, col]:
        return None
    return float(occ[row, col])


@pytest.mark.parametrize("algorithm", ["thesis", "bayes"])
def test_perpendicular_wall_at_3m(algorithm):
    m = Mapper(algorithm=algorithm)
    for s in range(20):
        m.integrate(measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=s))
    assert p_at(m, 3.025, 0.025) > 0.8
    occupied_x = [x for x in np.arange(0.025, 10, 0.05) if (p_at(m, x, 0.025) or 0) > 0.5]
    assert occupied_x and all(abs(x - 3.0) <= 0.2 + 0.025 for x in occupied_x)
    for x in (0.5, 1.5, 2.5):
        assert p_at(m, x, 0.025) < 0.5
    for x in (3.45, 5.0, 20.0):
        assert p_at(m, x, 0.025) is None


def _grazing(algorithm):
    m = Mapper(algorithm=algorithm)
    for s in range(20):  # wall along y = 3, seen from below
        m.integrate(measurement(0.0, 0.0, math.pi / 2, targets_m=[3.0], seed=s, t_s=s))
    before = p_at(m, 0.025, 3.025)
    for s in range(200):  # then along its length: nothing returns
        m.integrate(measurement(-4.0, 2.9, 0.0, targets_m=[], seed=100 + s, t_s=100 + s))
    return before, p_at(m, 0.025, 3.025)


def test_grazing_incidence_keeps_wall_with_thesis():
    before, after = _grazing("thesis")
    assert before > 0.8 and after > 0.8


def test_grazing_incidence_erodes_wall_with_bayes():
    before, after = _grazing("bayes")
    assert before > 0.8 and after < 0.5


def test_one_direction_bin_never_below_p_min_1():
    m = Mapper(algorithm="thesis")
    p_min_1 = None
    for s in range(300):
        m.integrate(measurement(0.0, 0.0, 0.05, targets_m=[], seed=s))
    lay = m.layers()
    one_bin = lay["known"] & (lay["direction_mask"] != 0)
    bits = np.vectorize(lambda v: bin(int(v)).count("1"))(lay["direction_mask"][one_bin])
    p = lay["occupancy"][one_bin][bits == 1]
    pm = lay["p_min"][one_bin][bits == 1]
    params = m.params
    k, floor, e = params["direction_bins"], params["p_min_floor"], params["p_min_exponent"]
    p_min_1 = floor + (0.5 - floor) * (1 - 1 / k) ** e
    assert p.size > 1000
    assert np.all(p >= p_min_1 - 1e-6)
    assert np.allclose(pm, p_min_1, atol=1e-6)
    assert abs(float(p.min()) - p_min_1) < 1e-5  # heavily scanned free cells sit on the bound


def test_exact_and_line_agree_within_21cm_at_25m():
    a = np.ones(145, np.float32)
    a[125] = 100.0
    pos = {}
    for arc in ("exact", "line"):
        m = Mapper(algorithm="thesis", arc=arc, r_max_m=26.0)
        m.integrate_arrays((0, 0, 0.5), 0.0, math.radians(26), RANGE_M, a)
        lay = m.layers()
        occ = lay["occupancy"]
        rows, cols = np.nonzero(lay["known"] & (occ >= 0.5 + 0.8 * (occ.max() - 0.5)))
        ox, oy = m.origin_xy_m
        x = ox + (cols + 0.5) * m.resolution_m
        y = oy + (rows + 0.5) * m.resolution_m
        pos[arc] = (x, y)
    xe, ye = pos["exact"]
    assert np.all(np.abs(np.hypot(xe, ye) - 25.0) < 0.1)
    xl, yl = pos["line"]
    assert np.sqrt(np.mean((np.hypot(xl, yl) - 25.0) ** 2)) <= 0.21 + 0.025
    on_axis = lambda x, y: x[np.abs(y) < 0.05].mean()  # noqa: E731
    assert abs(on_axis(xe, ye) - on_axis(xl, yl)) <= 0.21 + 0.025


def test_map_grows_in_every_direction_and_keeps_world_positions():
    m = Mapper(algorithm="thesis")
    m.integrate(measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=1, t_s=0))
    probes = [(3.025, 0.025), (1.025, 0.125), (2.025, -0.175)]
    before = [p_at(m, *xy) for xy in probes]
    origin0 = m.origin_xy_m
    for i, (x, y, b) in enumerate([(60, 0, 0), (-60, 0, 3.1), (0, 60, 1.5), (0, -60, -1.5)]):
        m.integrate(measurement(x, y, b, targets_m=[3.0], seed=2 + i, t_s=1 + i))
    assert m.origin_xy_m[0] < origin0[0] - 50 and m.origin_xy_m[1] < origin0[1] - 50
    h, w = m.occupancy().shape
    assert w * m.resolution_m > 120 and h * m.resolution_m > 120
    assert [p_at(m, *xy) for xy in probes] == before
    assert m.stats["tiles"] < 60  # memory follows the explored patches


def test_bad_inputs_are_skipped_with_counts():
    m = Mapper(algorithm="thesis")
    m.integrate(measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=1, t_s=10.0))
    ref = m.occupancy().copy()
    good = measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=2, t_s=11.0)
    assert m.integrate_arrays((float("nan"), 0, 0.5), 0.0, 0.45, RANGE_M, good.profile) == 0
    assert m.integrate_arrays((0, 0, 0.5), 0.0, 0.45, RANGE_M[:100], good.profile) == 0
    assert m.integrate_arrays((0, 0, 0.5), 0.0, 0.45, RANGE_M[::-1], good.profile) == 0
    assert m.integrate(measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=3, t_s=5.0)) == 0  # time went back
    st = m.stats
    assert st["skipped"]["non_finite_pose"] == 1
    assert st["skipped"]["length_mismatch"] == 1
    assert st["skipped"]["range_axis_not_increasing"] == 1
    assert st["skipped"]["unsorted_time"] == 1
    assert st["skipped_total"] == 4 and st["integrated"] == 1
    np.testing.assert_array_equal(m.occupancy(), ref)


def test_unsorted_batch_timestamps_are_an_error():
    m = Mapper(algorithm="thesis")
    xyz = np.zeros((3, 3))
    prof = np.stack([profile([3.0], s) for s in range(3)])
    with pytest.raises(InputError, match="t_s: .* index 2"):
        m.integrate_batch(xyz, 0.0, 0.45, RANGE_M, prof, t_s=[0.0, 1.0, 0.5])


def test_unknown_algorithm_and_parameter_are_named():
    with pytest.raises(InputError, match="algorithm: 'slam' is invalid.*thesis, bayes, octomap"):
        Mapper(algorithm="slam")
    with pytest.raises(InputError, match="parameter: 'r_fallof' is unknown.*r_falloff"):
        Mapper(algorithm="thesis", r_fallof=3)
    with pytest.raises(InputError, match="l_occ"):
        Mapper(algorithm="bayes", l_occ=-1.0)
    with pytest.raises(InputError, match="arc"):
        Mapper(algorithm="thesis", arc="curvy")
    with pytest.raises(InputError, match=r"hit_occ: true is invalid \(expected a finite number\)"):
        Mapper(algorithm="thesis", hit_occ=True)


def test_flags_travel_as_booleans():
    m = Mapper(algorithm="arc-carving", share_by_belief=False)
    assert m.params["share_by_belief"] is False and m.params["thin_crowded_looks"] is True
    with pytest.raises(InputError, match=r"occluded_weight: true is invalid \(expected a weight"):
        Mapper(algorithm="arc-carving", occluded_weight=True)
    with pytest.raises(InputError, match=r"share_by_belief: 2 is invalid \(expected true or false\)"):
        Mapper(algorithm="arc-carving", share_by_belief=2)


@pytest.mark.parametrize("name", ["hit_occ", "hit_free", "miss_occ", "miss_free"])
def test_sensor_model_offsets_keep_probabilities_inside_0_1(name):
    # p = ½ ± offset: 0.5 would make p(M|O) or p(M|F) 0 or 1 and the update undefined.
    with pytest.raises(InputError, match=rf"{name}: 0.5 is invalid \(expected 0 < value < 0.5"):
        Mapper(algorithm="thesis", **{name: 0.5})
    assert Mapper(algorithm="thesis", **{name: 0.49}).params[name] == pytest.approx(0.49)


def test_direction_bins_fit_the_16_bit_mask():
    with pytest.raises(InputError, match=r"direction_bins: 17 is invalid \(expected an integer 1…16\)"):
        Mapper(algorithm="thesis", direction_bins=17)
    assert Mapper(algorithm="thesis", direction_bins=16).params["direction_bins"] == 16


def test_batch_equals_one_by_one():
    recs = [measurement(0.1 * i, 0.0, 0.2 * i, targets_m=[2.0 + 0.1 * i], seed=i) for i in range(30)]
    a, b = Mapper(algorithm="thesis"), Mapper(algorithm="thesis")
    for r in recs:
        a.integrate(r)
    xyz = np.array([[*r.sensor_xy_m, r.mount.z_m] for r in recs])
    bearings = [r.bearing_rad for r in recs]
    counts = b.integrate_batch(xyz, bearings, recs[0].beamwidth_rad, RANGE_M, np.stack([r.profile for r in recs]))
    assert counts["integrated"] == 30 and counts["skipped"] == 0
    assert a.stats["cells_updated"] == b.stats["cells_updated"] == counts["cells_updated"]
    for k in a.layers():
        np.testing.assert_array_equal(a.layers()[k], b.layers()[k])


def test_params_are_effective_and_complete():
    m = Mapper(algorithm="thesis", r_falloff=3.0, arc="line")
    p = m.params
    assert p["r_falloff"] == 3.0 and p["arc"] == "line"
    assert set(p) == set(default_params("thesis"))
    assert default_params("thesis")["hit_occ"] == 0.3
    assert default_params("thesis")["direction_bins"] == 14
    assert default_params("thesis")["normal_exponent"] == 10
