"""arc-carving, the default mapper: its front end (targets, not bins) and the
geometric truths of its maps (docs/mapper.md)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from radarmap import SensorConfig
from radarmap._core import detect_targets_raw
from radarmap.errors import InputError
from radarmap.mapping import DEFAULT_ALGORITHM, Mapper, default_params
from radarmap.measurement import Measurement
from radarmap.sim import Simulator, load_scene

CFG = SensorConfig()  # thesis Table 4.1: 288 samples, saw, 250 MHz
RES_M = 0.05
SENSOR = {"mount": {"x": 0, "y": 0, "z": 0.5, "yaw_deg": 90},
          "config": {"pattern": "saw", "slope": 128, "nincr": 512, "bw_mhz": 250, "divisor": 8, "samples": 288,
                     "padding": 1}}


def ramp_tones(targets: list[tuple[float, float]], noise_rms: float, rng: np.random.Generator) -> np.ndarray:
    """IF block of static targets (range m, amplitude counts): beat tones that
    restart with every ramp (the DDS restarts the sweep), plus white noise."""
    t = np.arange(CFG.samples) / CFG.sample_rate_hz
    tr = np.mod(t, CFG.sweep_duration_s)
    x = np.zeros_like(t)
    for r, a in targets:
        x += a * np.cos(2 * np.pi * r / CFG.range_per_beat_hz_m * tr + rng.uniform(0, 2 * np.pi))
    x += noise_rms * rng.standard_normal(t.size)
    return np.clip(np.rint(x), -2048, 2047).astype(np.int16)


def detections(block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = detect_targets_raw(CFG, block[None, :])
    return np.asarray(d["range_m"]), np.asarray(d["snr"])


# -- front end -------------------------------------------------------------------
def test_the_default_algorithm_is_arc_carving() -> None:
    assert DEFAULT_ALGORITHM == "arc-carving"
    assert Mapper().algorithm == "arc-carving"
    assert {"pfa", "band_sigma", "occluded_weight"} <= set(default_params("arc-carving"))


def test_single_target_at_random_ranges_is_found_within_3_cm() -> None:
    rng = np.random.default_rng(7)
    for r in rng.uniform(1.2, 20.0, 40):
        rng_m, snr = detections(ramp_tones([(r, 400.0)], 8.0, rng))
        assert rng_m.size >= 1, f"target at {r:.2f} m not detected"
        k = int(np.argmax(snr))
        assert 10 * math.log10(snr[k]) >= 20.0
        assert abs(rng_m[k] - r) <= 0.03, f"target at {r:.3f} m found at {rng_m[k]:.3f} m"


def test_two_equal_targets_1_5_m_apart_are_both_found() -> None:
    rng = np.random.default_rng(3)
    for r0 in (2.3, 5.1, 9.7, 14.2):
        rng_m, _ = detections(ramp_tones([(r0, 300.0), (r0 + 1.5, 300.0)], 4.0, rng))
        for r in (r0, r0 + 1.5):
            assert np.min(np.abs(rng_m - r)) < 0.1, f"{r} m missing in {rng_m}"


def test_a_target_between_two_comb_lines_gives_one_detection() -> None:
    # The block spectrum of 3 ramps is a comb 3 bins apart; 1.5 bins off a line
    # is the worst case for the thesis's max-bin detector (two arcs).
    comb_m = 3 * CFG.range_bin_m
    rng = np.random.default_rng(11)
    for k in (5, 9, 14):
        r = (k + 0.5) * comb_m
        rng_m, _ = detections(ramp_tones([(r, 500.0)], 3.0, rng))
        assert rng_m.size == 1, f"{r:.2f} m gave {rng_m}"
        assert abs(rng_m[0] - r) < 0.03


def test_sigma_shrinks_with_snr() -> None:
    rng = np.random.default_rng(5)
    weak = detect_targets_raw(CFG, ramp_tones([(6.0, 60.0)], 8.0, rng)[None, :])
    strong = detect_targets_raw(CFG, ramp_tones([(6.0, 600.0)], 8.0, rng)[None, :])
    assert weak["sigma_m"][np.argmax(weak["snr"])] > strong["sigma_m"][np.argmax(strong["snr"])] > 0


def test_bad_parameters_name_the_field() -> None:
    with pytest.raises(InputError, match="pfa"):
        Mapper(pfa=0.0)
    with pytest.raises(InputError, match="band_sigma"):
        Mapper(band_sigma=-1)
    with pytest.raises(InputError, match="echo_weight"):
        Mapper(echo_weight="loud")
    with pytest.raises(InputError, match="unknown"):
        Mapper(sharpen_bins=4)  # a thesis parameter
    with pytest.raises(InputError, match=r"echo_floor_db: 3 is invalid \(expected a number of dB −200 … 0"):
        Mapper(echo_floor_db=3)
    with pytest.raises(InputError, match=r"passes: 4 is invalid \(expected 1, 2 or 3"):
        Mapper(passes=4)


def test_the_echo_floor_drops_echoes_below_it_relative_to_their_measurements_strongest() -> None:
    from radarmap.mapping.carving import strong_echoes

    # Two measurements: echoes at 0, −15 and −25 dB of the first's strongest; one echo; none.
    snr = np.array([100.0, 100.0 * 10 ** -1.5, 100.0 * 10 ** -2.5, 7.0])
    t = {"offsets": np.array([0, 3, 4, 4]), "range_m": np.array([2.0, 4.0, 6.0, 3.0]), "snr": snr,
         "sigma_m": np.full(4, 0.01), "amplitude": np.sqrt(snr), "min_range_m": 0.5, "max_range_m": 25.0}
    at_20 = strong_echoes(t, -20.0)
    assert at_20["offsets"].tolist() == [0, 2, 3, 3] and at_20["range_m"].tolist() == [2.0, 4.0, 3.0]
    assert at_20["amplitude"].tolist() == np.sqrt(snr[[0, 1, 3]]).tolist() and at_20["max_range_m"] == 25.0
    at_10 = strong_echoes(t, -10.0)
    assert at_10["offsets"].tolist() == [0, 1, 2, 2] and at_10["range_m"].tolist() == [2.0, 3.0]
    assert strong_echoes(t, -200.0) is t  # off: every echo, untouched


def test_a_cell_seen_once_behind_a_reflector_is_never_called_free_by_the_views_that_saw_through_it() -> None:
    from radarmap.mapping.carving import interpret_evidence

    # One view of an echo behind a mapped reflector adds `occluded_weight` (0.1)
    # of a view; many views from the other orientations saw through the cell.
    hit, free = np.zeros((1, 3, 8)), np.zeros((1, 3, 8))
    hit[0, 0, 2], hit[0, 1, 2] = 0.1, 0.02  # a wall seen once through glass; a stray tail
    free[:, :, [0, 4, 5, 6, 7]] = 10.0      # ten views in each of five other orientations
    p = interpret_evidence(hit, free, **{k: v for k, v in default_params(DEFAULT_ALGORITHM).items()
                                        if k in ("prior", "full_free_bins", "p_free_floor", "lam", "lam_other")})
    occ = p["occupancy"][0]
    assert occ[0] >= 0.3, f"the wall seen through glass is called free: p = {occ[0]}"
    assert occ[1] < 0.196 and occ[2] < 0.196, f"stray evidence or none: free, p = {occ[1:]}"


# -- maps --------------------------------------------------------------------------
def _map(scene: dict, algorithm: str = DEFAULT_ALGORITHM, **params) -> Mapper:
    sim = Simulator(load_scene({"version": 1, "name": "t", "seed": 1, **scene}), seed=1)
    mapper = Mapper(RES_M, algorithm, **params)
    for rec in sim.run():
        mapper.integrate(rec)
    return mapper


def _column(mapper: Mapper, x_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cell-centre y, p, known) of the map column at x."""
    layers = mapper.layers()
    x0, y0 = mapper.origin_xy_m
    col = int((x_m - x0) / RES_M)
    ys = y0 + (np.arange(layers["occupancy"].shape[0]) + 0.5) * RES_M
    return ys, layers["occupancy"][:, col], layers["known"][:, col]


WALL_SCENE = {
    "walls": [{"material": "brick", "thickness": 0.3, "points": [[-5, 3], [15, 3]]}],
    "robot": {"trajectory": {"waypoints": [[0, 0], [10, 0]], "speed": 0.5, "turn_rate_deg_s": 45}},
    "sensor": {**SENSOR, "rate_hz": 20},
}


@pytest.mark.parametrize("passes", [1, 2, 3])
def test_a_wall_seen_from_several_positions_is_one_thin_wall_at_its_place(passes: int) -> None:
    # passes 2 replays every look against the finished map, 3 once more
    # against the second pass's (docs/mapper.md)
    mapper = _map(WALL_SCENE, passes=passes)
    for x in (3.0, 5.0, 7.0):
        ys, p, known = _column(mapper, x)
        occ = ys[known & (p >= 0.65)]
        assert occ.size >= 1, f"no wall at x = {x}"
        assert occ.size <= 2, f"band of {occ.size} cells at x = {x}: {occ}"
        assert abs(occ.min() - 3.0) <= 0.05 + RES_M / 2, f"wall face at {occ.min()} m, expected 3.0"
        # free before: the cells the beam crossed; unknown behind the wall
        before = (ys > 0.8) & (ys < 2.7)
        assert np.all(p[before & known] < 0.5) and known[before].mean() > 0.9
        behind = ys > 3.5
        assert not np.any(known[behind] & (p[behind] >= 0.65))


def test_captures_shorter_than_one_ramp_map_the_wall_too() -> None:
    # 96 samples at Table 4.1 are a little less than one ramp (≈ 96.4): no ramp
    # restart inside, so the capture is transformed as the part of a ramp it is
    cfg = SensorConfig(samples=96)
    assert cfg.samples < cfg.sweep_duration_s * cfg.sample_rate_hz
    scene = {**WALL_SCENE, "sensor": {**WALL_SCENE["sensor"], "config": {**SENSOR["config"], "samples": 96}}}
    mapper = _map(scene)
    for x in (3.0, 5.0, 7.0):
        ys, p, known = _column(mapper, x)
        occ = ys[known & (p >= 0.65)]
        assert 1 <= occ.size <= 2, f"band of {occ.size} cells at x = {x}: {occ}"
        assert abs(occ.min() - 3.0) <= 0.05 + RES_M / 2, f"wall face at {occ.min()} m, expected 3.0"


def test_the_ground_the_robot_drove_over_is_free_and_nothing_else_changes() -> None:
    # The side-facing sensor never looks at its own path; the robot was there.
    on, off = _map(WALL_SCENE), _map(WALL_SCENE, traversed_radius_m=0.0)
    for x in (3.0, 5.0, 7.0):
        ys, p, known = _column(on, x)
        path = np.abs(ys) <= 0.1
        assert np.all(known[path] & (p[path] <= 0.196)), f"path at x = {x}: p {p[path]}"
        far = (ys < -0.4) & (ys > -2.0)  # behind the sensor, beyond the footprint: never seen
        assert not np.any(known[far] & (p[far] <= 0.196))
        ys0, p0, known0 = _column(off, x)
        path0 = np.abs(ys0) <= 0.1  # (outside the map altogether: nothing painted it)
        assert not np.any(known0[path0] & (p0[path0] <= 0.196)), "free only by traversal"
        wall = lambda y, q, k: y[k & (q >= 0.65)]  # noqa: E731
        assert np.array_equal(wall(ys, p, known), wall(ys0, p0, known0)), "the walls are the same"
    with pytest.raises(InputError, match="traversed_radius_m"):
        Mapper(RES_M, traversed_radius_m=-1)


def _occupied_distances(mapper: Mapper, x: float, y: float) -> np.ndarray:
    layers = mapper.layers()
    rows, cols = np.nonzero(layers["known"] & (layers["occupancy"] >= 0.65))
    x0, y0 = mapper.origin_xy_m
    return np.hypot(x0 + (cols + 0.5) * RES_M - x, y0 + (rows + 0.5) * RES_M - y)


def test_a_point_reflector_seen_across_a_sweep_is_concentrated_not_a_fan_of_arcs() -> None:
    # A corner reflector 4 m ahead of a sensor that sweeps ±40° while it drives
    # past. The thesis paints each view's whole arc; carving removes the arcs'
    # cells that other views saw through. What carving cannot remove are the
    # far flanks of the first and last views' arcs, which no view sees from
    # closer (docs/mapper.md, "Limits"): the map is a blob with two thin wings.
    scene = {"walls": [], "targets": [{"kind": "corner_reflector", "position": [5.0, 4.0], "rcs_dbsm": 15}],
             "robot": {"trajectory": {"waypoints": [[2, 0], [8, 0]], "speed": 0.4, "turn_rate_deg_s": 45}},
             "sensor": {**SENSOR, "rate_hz": 40, "sweep": {"amplitude_deg": 40, "period_s": 3}}}
    carving = _occupied_distances(_map(scene), 5.0, 4.0)
    thesis = _occupied_distances(_map(scene, algorithm="thesis"), 5.0, 4.0)
    assert carving.size > 0 and np.min(carving) <= 0.1, "the reflector itself is mapped"
    assert carving.size * 5 < thesis.size, f"{carving.size} occupied cells vs the thesis's {thesis.size}"
    assert np.mean(carving <= 0.4) > 2.5 * np.mean(thesis <= 0.4)
    assert np.median(carving) < 1.5, "half the occupied cells lie within 1.5 m (a 26° arc at 4 m spans 1.8 m)"


@pytest.mark.parametrize("passes, transparent_ratio", [(2, 0.0), (3, 0.0), (2, 2.0)])
def test_a_mirror_ghost_behind_a_metal_wall_is_not_marked_occupied(passes: int, transparent_ratio: float) -> None:
    # Sensor between a corner reflector (behind it, at y = -2) and a metal wall
    # 3 m ahead: the reflector's mirror image appears 5 m behind the metal.
    scene = {"walls": [{"material": "metal", "thickness": 0.1, "points": [[-6, 3], [16, 3]]}],
             "targets": [{"kind": "corner_reflector", "position": [5.0, -2.0], "rcs_dbsm": 20}],
             "robot": {"trajectory": {"waypoints": [[1, 0], [9, 0]], "speed": 0.5, "turn_rate_deg_s": 45}},
             "sensor": {**SENSOR, "rate_hz": 40}}
    mapper = _map(scene, passes=passes, transparent_ratio=transparent_ratio)
    layers = mapper.layers()
    x0, y0 = mapper.origin_xy_m
    rows, cols = np.nonzero(layers["known"] & (layers["occupancy"] >= 0.65))
    ys = y0 + (rows + 0.5) * RES_M
    assert np.any(np.abs(ys - 3.0) <= 0.1), "the metal wall itself is mapped"
    assert not np.any(ys > 3.6), f"{np.sum(ys > 3.6)} occupied cells behind the metal wall (ghosts)"


def test_a_wall_seen_through_a_slanted_glass_pane_counts_in_full() -> None:
    # A glass pane 20° off the sensor's line of sight (specular: it returns
    # little that way) in front of a brick wall, whose echo is the stronger.
    # With occluded_weight 0 and every mapped reflector an occluder, an echo
    # behind the mapped pane counts only through transparent_ratio: without it
    # the wall is almost lost, with it it is mapped.
    slope = 0.36
    scene = {"walls": [{"material": "glass", "thickness": 0.01, "points": [[0, 1.5], [12, 1.5 + 12 * slope]]},
                       {"material": "brick", "thickness": 0.2, "points": [[-6, 7], [16, 7]]}],
             "robot": {"trajectory": {"waypoints": [[1, 0], [7, 0]], "speed": 0.5, "turn_rate_deg_s": 45}},
             "sensor": {**SENSOR, "rate_hz": 40}}

    def columns(**params) -> tuple[int, int]:
        # (every look a full view: this drive's 48 looks per pose cell sit at
        # max_looks_per_pose, whose 0.93 of a view moves the wall's margin; and
        # every echo at its own weight: range attenuation moves it too)
        # (and the sharing as the rule was measured: the wider wedge's flank
        # cells and the sharing by mass move the wall's margin too)
        mapper = _map(scene, **{"occluded_weight": 0.0, "occluder_seen_sigma": 0.0, "max_looks_per_pose": 0,
                                "range_falloff_m": 0.0, "hit_wedge_beamwidths": 1.0, "share_mass_power": 0.0,
                                **params})
        layers = mapper.layers()
        x0, y0 = mapper.origin_xy_m
        rows, cols = np.nonzero(layers["known"] & (layers["occupancy"] >= 0.65))
        xs, ys = x0 + (cols + 0.5) * RES_M, y0 + (rows + 0.5) * RES_M
        pane = np.abs(ys - (1.5 + slope * xs)) <= 0.15
        wall = np.abs(ys - 7.0) <= 0.15
        return len(np.unique(cols[pane])), len(np.unique(cols[wall]))

    pane_off, wall_off = columns(transparent_ratio=0.0)
    pane_on, wall_on = columns(transparent_ratio=2.0)
    assert pane_off > 20 and pane_on == pane_off, "the pane is mapped either way"
    assert wall_on > 3 * wall_off, f"wall columns {wall_on} with the rule, {wall_off} without"
    assert wall_on * RES_M > 6.0, "the wall is mapped over more than 6 m"
    # The pane faces the beam within 34° yet returned nothing to most looks, so
    # by default (occluder_seen_sigma) it does not occlude them: the wall shows
    # without the transparency rule.
    pane_seen, wall_seen = columns(occluder_seen_sigma=0.5)
    assert pane_seen > 20 and wall_seen > 3 * wall_off, f"wall columns {wall_seen}, {wall_off} with every occluder"


def test_a_wall_seen_perpendicularly_then_at_grazing_incidence_keeps_no_holes() -> None:
    # First a side-facing pass along the wall, then the sensor looks along it
    # (grazing) for a long drive: the grazing views see nothing of it.
    scene = {"walls": [{"material": "brick", "thickness": 0.3, "points": [[0, 2], [12, 2]]},
                       {"material": "brick", "thickness": 0.3, "points": [[14, -3], [14, 6]]}],
             "robot": {"trajectory": {"waypoints": [[1, 0], [6, 0], [6, 1.2], [1, 1.2], [1, 1.4], [6, 1.4]],
                                      "speed": 0.5, "turn_rate_deg_s": 30}},
             "sensor": {**SENSOR, "rate_hz": 20, "mount": {"x": 0, "y": 0, "z": 0.5, "yaw_deg": 90}}}
    # After the first leg (x 1 → 6, wall on the left) the robot turns back and
    # forth: on the return legs the sensor faces away or along the wall.
    mapper = _map(scene)
    for x in np.arange(2.0, 5.5, 0.5):
        ys, p, known = _column(mapper, x)
        wall = np.abs(ys - 2.0) <= 0.15
        assert np.any(known[wall] & (p[wall] >= 0.65)), f"wall lost at x = {x}"
        assert not np.any(known[wall] & (p[wall] <= 0.196)), f"wall called free at x = {x}"


def _static_measurement(raw: np.ndarray) -> Measurement:
    from radarmap.measurement import Pose2D, SensorMount

    return Measurement(seq=0, t_s=0.0, robot=Pose2D(0, 0, 0), mount=SensorMount(), pan_rad=0.0,
                       beamwidth_rad=math.radians(26), range_m=np.asarray(CFG.range_axis_m(), dtype=np.float32),
                       profile=np.zeros(CFG.n_bins, np.float32), raw_if=raw, config=CFG)


def test_profiles_without_raw_if_go_through_the_same_detector() -> None:
    # The same measurement with and without its raw IF: both map the target's arc.
    rng = np.random.default_rng(2)
    raw = ramp_tones([(4.0, 400.0)], 5.0, rng)
    from radarmap.processing import range_profile

    prof = range_profile(raw, CFG)
    with_raw = Mapper(RES_M)
    with_raw.integrate(_static_measurement(raw))
    m = _static_measurement(raw)
    without = Mapper(RES_M)
    without.integrate(Measurement(**{**m.__dict__, "raw_if": None, "profile": prof, "config": None}))
    for mp in (with_raw, without):
        layers = mp.layers()
        assert layers["hit_weight"].max() > 0.1
        assert mp.stats["integrated"] == 1


# -- two passes: order-independent, resumable ---------------------------------------
def _records(scene: dict) -> list[Measurement]:
    sim = Simulator(load_scene({"version": 1, "name": "t", "seed": 1, **scene}), seed=1)
    return [r for r in sim.run() if isinstance(r, Measurement)]


GHOST_SCENE = {"walls": [{"material": "metal", "thickness": 0.1, "points": [[-6, 3], [16, 3]]},
                         {"material": "glass", "thickness": 0.05, "points": [[-6, 1.5], [16, 1.5]]}],
               "targets": [{"kind": "corner_reflector", "position": [5.0, 2.2], "rcs_dbsm": 10}],
               "robot": {"trajectory": {"waypoints": [[1, 0], [9, 0]], "speed": 0.5, "turn_rate_deg_s": 45}},
               "sensor": {**SENSOR, "rate_hz": 40, "sweep": {"amplitude_deg": 40, "period_s": 2}}}


def test_the_default_map_does_not_depend_on_the_order_of_the_looks() -> None:
    # The first pass is per cell and the second reads only the finished first
    # pass, so reversing the drive changes nothing but the order of each cell's
    # float sums. With `passes` 1 each echo is shared by the map the earlier
    # looks left, so there the order shows.
    recs = _records(GHOST_SCENE)
    assert sum(1 for r in recs if r.raw_if is not None) == len(recs) > 100

    def layers(order, **params):
        m = Mapper(RES_M, **params)
        for r in order:
            m.integrate(dataclasses.replace(r, t_s=0.0))  # equal stamps: any order is time order
        return m.layers(), m.origin_xy_m

    (fwd, o1), (rev, o2) = layers(recs), layers(recs[::-1])
    assert o1 == o2 and fwd["occupancy"].shape == rev["occupancy"].shape
    assert np.allclose(fwd["hit_weight"], rev["hit_weight"], rtol=1e-4, atol=1e-5)
    assert np.array_equal(fwd["occupancy"] >= 0.65, rev["occupancy"] >= 0.65)
    # A third pass reads only the finished second pass: order-independent too.
    (fwd3, _), (rev3, _) = layers(recs, passes=3), layers(recs[::-1], passes=3)
    assert np.allclose(fwd3["hit_weight"], rev3["hit_weight"], rtol=1e-4, atol=1e-5)
    assert not np.allclose(fwd3["hit_weight"], fwd["hit_weight"], rtol=1e-4, atol=1e-5), "the third pass changes the map"
    (fwd1, _), (rev1, _) = layers(recs, passes=1), layers(recs[::-1], passes=1)
    assert not np.allclose(fwd1["hit_weight"], rev1["hit_weight"], rtol=1e-4, atol=1e-5)


def test_a_drive_recorded_ten_times_as_densely_maps_the_same() -> None:
    # The ghost scene driven without the sweep, at 50 and at 500 measurements/s:
    # the looks from one pose see the same geometry, ghosts included, so the
    # denser log must not hold ten times their evidence (max_looks_per_pose).
    scene = {**GHOST_SCENE, "sensor": {k: v for k, v in GHOST_SCENE["sensor"].items() if k != "sweep"}}

    def occupied(rate_hz: float, **params) -> tuple[int, int, float]:
        m = Mapper(RES_M, **params)
        for r in _records({**scene, "sensor": {**scene["sensor"], "rate_hz": rate_hz}}):
            m.integrate(r)
        layers = m.layers()
        rows, _ = np.nonzero(layers["known"] & (layers["occupancy"] >= 0.65))
        ys = m.origin_xy_m[1] + (rows + 0.5) * RES_M
        behind = m.origin_xy_m[1] + (np.arange(layers["hit_weight"].shape[0]) + 0.5) * RES_M > 3.3
        # All occupied cells, those behind the metal wall, and the reflector
        # evidence there (views): the ghost cells near the threshold come and go
        # with which crowded looks are drawn (`thin_crowded_looks` keys each look
        # by its bits: a weight changed by 1e-7 moved them from 9 / 5 to 16 / 27
        # cells at 50 / 500 per s), their evidence does not.
        return len(ys), int(np.sum(ys > 3.3)), float(layers["hit_weight"][behind].sum())

    (n_slow, _, ev_slow), (n_fast, _, ev_fast) = occupied(50), occupied(500)
    assert n_slow > 200 and abs(n_fast - n_slow) <= 0.2 * n_slow, f"{n_fast} occupied cells at 500/s, {n_slow} at 50/s"
    assert ev_slow > 10 and ev_fast <= 1.5 * ev_slow, f"{ev_fast:.0f} views behind the metal at 500/s, {ev_slow:.0f} at 50/s"
    # Every look a full view: the denser log paints the ghosts ten times over.
    n_off, ghosts_off, ev_off = occupied(500, max_looks_per_pose=0)
    assert n_off > 2 * n_fast and ghosts_off > 100 and ev_off > 3 * ev_fast, (n_off, ghosts_off, ev_off)
    # Online (passes 1) a look counts the looks before it: the ghosts grow as
    # the logarithm of the density, not ten times (without the share: 4×).
    (_, online_slow, _), (_, online_fast, _) = occupied(50, passes=1), occupied(500, passes=1)
    _, online_off, _ = occupied(500, passes=1, max_looks_per_pose=0)
    assert online_fast <= 2 * online_slow and online_off > 2 * online_fast, (online_slow, online_fast, online_off)


def test_a_map_exported_midway_and_continued_equals_one_built_at_once() -> None:
    recs = _records(GHOST_SCENE)
    half = len(recs) // 2
    once, twice = Mapper(RES_M), Mapper(RES_M)
    for r in recs:
        once.integrate(r)
    for r in recs[:half]:
        twice.integrate(r)
    twice.layers()  # runs the second pass over the first half
    for r in recs[half:]:
        twice.integrate(r)
    a, b = once.layers(), twice.layers()
    assert set(a) == set(b)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_a_preview_shows_the_first_pass_and_leaves_the_map_as_if_never_previewed() -> None:
    recs = _records(GHOST_SCENE)
    previewed, plain = Mapper(RES_M), Mapper(RES_M)
    for i, r in enumerate(recs):
        previewed.integrate(r)
        plain.integrate(r)
        if i % 40 == 0:
            previewed.map(preview=True)  # a live viewer's redraw
    first = previewed.map(preview=True).layers
    final = previewed.layers()
    # The first pass shares no echo and tests none against occluders: not the map.
    assert first["hit_weight"].shape == final["hit_weight"].shape
    assert not np.allclose(first["hit_weight"], final["hit_weight"])
    for k, v in plain.layers().items():
        assert np.array_equal(v, final[k]), k


def _wall_and_later_echo_evidence(reflectors: list[tuple[int, int, int]] | None) -> tuple[float, float]:
    """Looks along +x from x = 0, y ∈ [−1, 1]: a wall echo at 3 m and a later
    echo at 5 m. Returns the second pass's reflector evidence summed over the
    cells at x ≈ 3 m and at x ≈ 5 m (|y| ≤ 0.5 m)."""
    from radarmap._core import CarvingMapper

    res = 0.05
    m = CarvingMapper(res)
    y = np.linspace(-1.0, 1.0, 41)
    n = len(y)
    m.integrate_batch(np.column_stack([np.zeros(n), y]), np.zeros(n), np.full(n, math.radians(26)),
                      np.full(n, 0.3), np.full(n, 25.0), np.arange(0, 2 * n + 1, 2, dtype=np.int64),
                      np.tile([3.0, 5.0], n), np.full(2 * n, 0.03), np.tile([1.0, 0.5], n))
    m.set_reflector_cells(reflectors)
    m.refine()
    e = m.export()
    hit = e["hit"].sum(axis=2)
    x = (e["col_min"] + np.arange(hit.shape[1]) + 0.5) * res
    yc = (e["row_min"] + np.arange(hit.shape[0]) + 0.5) * res
    rows = np.abs(yc) <= 0.5
    at = lambda x0: float(hit[np.ix_(rows, np.abs(x - x0) <= 0.1)].sum())  # noqa: E731
    return at(3.0), at(5.0)


def test_reflectors_handed_in_replace_the_first_pass_own_as_occluders() -> None:
    # The first pass maps the wall at 3 m, which then occludes the 5 m echo
    # (a tenth of its weight). Handing in no reflectors lets it in at full
    # weight; handing in the wall's cells occludes it again. The wall's own
    # evidence (the first echo, never tested) is the same in all three.
    own_wall, own_behind = _wall_and_later_echo_evidence(None)
    none_wall, none_behind = _wall_and_later_echo_evidence([])
    wall_cells = [(col, row, 0) for col in (59, 60) for row in range(-40, 40)]  # x ∈ [2.95, 3.05) m
    given_wall, given_behind = _wall_and_later_echo_evidence(wall_cells)
    assert own_wall > 0 and own_wall == pytest.approx(none_wall, rel=1e-6) == pytest.approx(given_wall, rel=1e-6)
    assert none_behind > 5 * own_behind, (none_behind, own_behind)
    assert given_behind == pytest.approx(own_behind, rel=0.2), (given_behind, own_behind)


def _two_echo_evidence(weights: tuple[float, float], **params) -> dict[str, np.ndarray]:
    """Looks along +x from x = 0, y ∈ [−1, 1] with echoes at 3 m and 5 m of the
    given weights; the second pass's evidence summed over orientations and over
    the rows |y| ≤ 0.5 m, per column centre x."""
    from radarmap._core import CarvingMapper

    res = 0.05
    m = CarvingMapper(res, params)
    y = np.linspace(-1.0, 1.0, 41)
    n = len(y)
    m.integrate_batch(np.column_stack([np.zeros(n), y]), np.zeros(n), np.full(n, math.radians(26)),
                      np.full(n, 0.3), np.full(n, 25.0), np.arange(0, 2 * n + 1, 2, dtype=np.int64),
                      np.tile([3.0, 5.0], n), np.full(2 * n, 0.03), np.tile(weights, n))
    m.refine()
    e = m.export()
    yc = (e["row_min"] + np.arange(e["hit"].shape[0]) + 0.5) * res
    rows = np.abs(yc) <= 0.5
    return {"x": (e["col_min"] + np.arange(e["hit"].shape[1]) + 0.5) * res,
            "hit": e["hit"].sum(axis=2)[rows].sum(axis=0), "free": e["free"].sum(axis=2)[rows].sum(axis=0)}


def test_evidence_below_the_floor_is_not_painted_and_a_weak_first_echo_still_ends_the_free_space() -> None:
    near5 = lambda ev: np.abs(ev["x"] - 5.0) <= 0.5  # noqa: E731
    at5 = lambda ev: ev["hit"][near5(ev)].sum()  # noqa: E731
    seen = {"occluded_weight": 1.0}  # the wall at 3 m hides nothing: the floor alone decides
    # A later echo 23 dB down (0.005 of a view) is below the 0.01 floor: no
    # evidence at 5 m; with the floor off it is there.
    assert at5(_two_echo_evidence((1.0, 0.005), **seen)) == 0.0
    assert at5(_two_echo_evidence((1.0, 0.005), **seen, evidence_floor=0.0)) > 0.0
    # One 13 dB down (0.05) is painted, on a band narrower than band_sigma's
    # 3σ (to √(2 ln 5) = 1.8σ) that still holds nearly all its evidence.
    on, full = _two_echo_evidence((1.0, 0.05), **seen), _two_echo_evidence((1.0, 0.05), **seen, evidence_floor=0.0)
    width = lambda ev: np.ptp(ev["x"][near5(ev) & (ev["hit"] > 0)])  # noqa: E731
    assert 0 < width(on) < 0.8 * width(full), (width(on), width(full))
    assert at5(on) == pytest.approx(at5(full), rel=0.15)
    # Behind the mapped wall (occluded_weight 0.1) the same echo would add
    # 0.005 of a view: not painted; with the floor off, a tenth of the above.
    assert at5(_two_echo_evidence((1.0, 0.05))) == 0.0
    assert at5(_two_echo_evidence((1.0, 0.05), evidence_floor=0.0)) == pytest.approx(0.1 * at5(full), rel=0.3)
    # A first echo below the floor paints no reflector but still ends the
    # free space: nothing between it and the strong echo behind is claimed free.
    weak_first = _two_echo_evidence((0.005, 1.0))
    between = (weak_first["x"] > 3.3) & (weak_first["x"] < 4.7)
    assert weak_first["hit"][np.abs(weak_first["x"] - 3.0) <= 0.3].sum() == 0.0
    assert weak_first["free"][between].sum() == 0.0 and weak_first["free"][weak_first["x"] < 2.5].sum() > 0
    assert at5(weak_first) > 0


def test_free_space_between_echoes_is_counted_once_by_the_second_pass() -> None:
    # behind_free_weight paints free evidence between two echoes; the second
    # pass keeps the first pass's free evidence and must not add it again.
    first = _two_echo_evidence((1.0, 1.0), behind_free_weight=0.5, passes=1)
    final = _two_echo_evidence((1.0, 1.0), behind_free_weight=0.5)
    between = (first["x"] > 3.4) & (first["x"] < 4.6)
    assert first["free"][between].sum() > 0
    assert np.allclose(final["free"], first["free"], rtol=1e-5), "the free layers differ"


def test_a_fork_maps_the_looks_so_far_while_the_mapper_goes_on() -> None:
    # The live view of the two-pass map (radarmap.gui.two_pass) runs both passes on a fork.
    sim = Simulator(load_scene({"version": 1, "name": "t", "seed": 1, **WALL_SCENE}), seed=1)
    ms = [r for r in sim.run() if isinstance(r, Measurement)]
    half = len(ms) // 2
    mapper, first_half, whole = Mapper(RES_M), Mapper(RES_M), Mapper(RES_M)
    for m in ms[:half]:
        mapper.integrate(m)
        first_half.integrate(m)
    fork = mapper.fork()
    for m in ms[half:]:
        mapper.integrate(m)
    for m in ms:
        whole.integrate(m)
    for a, b in ((fork, first_half), (mapper, whole)):
        la, lb = a.layers(), b.layers()
        assert np.array_equal(la["occupancy"], lb["occupancy"]) and np.array_equal(la["known"], lb["known"])
    assert fork.layers()["known"].sum() < whole.layers()["known"].sum()  # the fork holds the first half only
    with pytest.raises(InputError, match="passes"):
        Mapper(RES_M, passes=1).fork()
    with pytest.raises(InputError, match="fork"):
        Mapper(RES_M, "thesis").fork()


def test_range_attenuation_halves_an_echo_at_the_falloff_range_and_is_off_by_default() -> None:
    from radarmap.mapping.carving import range_weights

    assert default_params("arc-carving")["range_falloff_m"] == 0.0
    np.testing.assert_allclose(range_weights(np.array([0.0, 10.0, 30.0]), 10.0), [1.0, 0.5, 0.1])
    np.testing.assert_array_equal(range_weights(np.array([5.0, 50.0]), 0.0), [1.0, 1.0])
    with pytest.raises(InputError, match=r"range_falloff_m: -1 is invalid \(expected a distance 0 … 10000 m"):
        Mapper(range_falloff_m=-1)


def test_range_attenuation_halves_a_looks_reflector_evidence_at_the_falloff_range() -> None:
    from radarmap.mapping.carving import CarvingBackend

    # One look along +x with one echo at 10 m: its reflector evidence (as the
    # first pass paints it, before the belief sharing reweighs the arc) with the
    # falloff at 10 m is half of what it is without.
    t = {"offsets": np.array([0, 1]), "range_m": np.array([10.0]), "snr": np.array([1000.0]),
         "sigma_m": np.array([0.05]), "amplitude": np.array([math.sqrt(1000.0)]),
         "min_range_m": 0.5, "max_range_m": 25.0}
    peaks = []
    for falloff_m in (0.0, 10.0):
        b = CarvingBackend(0.1, {**default_params("arc-carving"), "range_falloff_m": falloff_m})
        b.integrate_targets(np.zeros((1, 2)), 0.0, math.radians(26.0), t)
        peaks.append(float(b.export(preview=True)["hit_weight"].max()))
    assert peaks[0] > 0.1 and peaks[1] == pytest.approx(0.5 * peaks[0], rel=1e-4), peaks
