"""Python API of the simulator: scenes, errors, runs, batch, determinism, physics spot checks."""

import math

import numpy as np
import pytest
import radarmap
from radarmap.errors import SceneError
from radarmap.measurement import LaserScan, Measurement
from radarmap.sim import Simulator, builtin_scene, list_builtin_scenes, load_scene


def test_builtin_scenes_load():
    names = list_builtin_scenes()
    assert "indoor" in names and "open" in names
    sc = builtin_scene("indoor")
    assert sc.name == "indoor" and 40 < sc.duration_s < 90
    with pytest.raises(SceneError, match="unknown built-in 'nope'"):
        builtin_scene("nope")


@pytest.mark.parametrize(
    "scene,message",
    [
        ({"walls": [{"material": "bricks", "points": [[0, 0], [1, 0]]}]}, "walls[0].material: unknown 'bricks' (known: air, paper,"),
        ({"walls": [{"material": "brick", "points": [[0, 0]]}]}, "walls[0].points: needs at least 2 points"),
        ({"robot": {"trajectory": {"waypoints": [[0, 0], [1, 0]], "speed": -1}}}, "robot.trajectory.speed: -1 is invalid (expected a positive number of m/s)"),
        ({"sensor": {"config": {"divisor": 600}}}, "sensor.config.divisor: 600 is invalid (expected an integer in 1..=512)"),
        ({"walls": [{"material": "brick", "thickness": "thick", "points": [[0, 0], [1, 0]]}]}, "walls[0].thickness: invalid type: string"),
        ({"wals": []}, "wals: unknown field (expected one of"),
        ({"robot": {"trajectory": {"file": "does-not-exist.csv"}}}, "robot.trajectory.file: cannot read 'does-not-exist.csv'"),
        ("walls: [{material: brick\n", "scene: malformed YAML:"),
    ],
)
def test_bad_scenes_raise_scene_error_with_field_path(scene, message):
    with pytest.raises(SceneError) as e:
        load_scene(scene)
    text = str(e.value)
    assert text.startswith(message), text
    assert "\n" not in text


def test_scene_file_with_csv_trajectory(tmp_path):
    (tmp_path / "traj.csv").write_text("t,x,y,theta\n0,0,0,0\n2,1,0,0\n")
    (tmp_path / "s.yaml").write_text("robot: {trajectory: {file: traj.csv}}\nsensor: {rate_hz: 10}\n")
    sim = Simulator(load_scene(tmp_path / "s.yaml"))
    ms = [m for m in sim.run() if isinstance(m, Measurement)]
    assert len(ms) == 20
    assert ms[10].robot.x_m == pytest.approx(0.5)


def test_run_yields_measurements_and_scans_in_time_order():
    sim = Simulator(builtin_scene("indoor"))
    assert isinstance(sim.config, radarmap.SensorConfig)
    assert sim.scene_name == "indoor" and sim.rate_hz == 50
    items = list(sim.run(duration_s=1.0))
    ms = [i for i in items if isinstance(i, Measurement)]
    scans = [i for i in items if isinstance(i, LaserScan)]
    assert len(ms) == 50 and len(scans) == 10
    ts = [i.t_s for i in items]
    assert ts == sorted(ts)
    m = ms[0]
    assert m.raw_if.dtype == np.int16 and m.raw_if.shape == (288,)
    assert m.profile.dtype == np.float32 and m.range_m.dtype == np.float32
    assert m.profile.shape == m.range_m.shape == (145,)
    assert m.range_m[1] == pytest.approx(sim.config.range_bin_m, rel=1e-6)
    assert m.mount.yaw_rad == pytest.approx(math.pi / 2)
    assert np.isfinite(scans[0].ranges_m).any()


def test_batch_matches_run_and_is_deterministic():
    a = Simulator(builtin_scene("indoor"), seed=5).simulate_batch(20)
    b = Simulator(builtin_scene("indoor"), seed=5).simulate_batch(20)
    c = Simulator(builtin_scene("indoor"), seed=6).simulate_batch(20)
    assert np.array_equal(a["raw_if"], b["raw_if"])
    assert not np.array_equal(a["raw_if"], c["raw_if"])
    assert a["raw_if"].shape == (20, 288) and a["profile"].shape == (20, 145)
    assert a["robot"].shape == (20, 3) and a["odometry"].shape == (20, 3)
    sim = Simulator(builtin_scene("indoor"), seed=5)
    ms = [m for m in sim.run(0.2) if isinstance(m, Measurement)]
    assert np.array_equal(np.stack([m.raw_if for m in ms]), a["raw_if"][: len(ms)])
    assert np.allclose(np.stack([m.profile for m in ms]), a["profile"][: len(ms)])


def test_config_override_changes_samples():
    cfg = radarmap.SensorConfig(samples=384)
    sim = Simulator(builtin_scene("indoor"), config=cfg)
    assert sim.config.samples == 384
    assert sim.measure_at(2.0, 2.0, 0.5, 1.57).shape == (384,)


def test_config_and_a_measurement_carrying_it_survive_pickling():
    # Process pools and case caches pickle measurements with their raw IF's config.
    import pickle

    cfg = radarmap.SensorConfig(samples=576, window="hann", pattern="triangle")
    back = pickle.loads(pickle.dumps(cfg))
    assert back == cfg and back.samples == 576 and back.window == "hann"
    assert back != radarmap.SensorConfig()
    m = next(r for r in Simulator(builtin_scene("indoor"), config=cfg).run() if isinstance(r, Measurement))
    m2 = pickle.loads(pickle.dumps(m))
    assert m2.config == cfg
    np.testing.assert_array_equal(m2.raw_if, m.raw_if)


def _single_target(r, **kw):
    return load_scene({"targets": [{"kind": "corner_reflector", "position": [r, 0.0], "rcs_dbsm": 20, **kw}]})


def test_single_target_found_by_max_response():
    rng = np.random.default_rng(1)
    for seed in range(3):
        for r in rng.uniform(1.0, 20.0, 5):
            sim = Simulator(_single_target(float(r)), seed=seed)
            raw = sim.measure_at(0.0, 0.0, 0.5, 0.0)
            prof = radarmap._core.range_profile(sim.config, raw)
            k = int(np.argmax(prof[2:])) + 2
            # ramp-periodic IF: the comb line nearest the target (≤ 1.5 bins), see docs/simulator.md
            assert abs(k * sim.config.range_bin_m - r) <= 1.5 * sim.config.range_bin_m + 0.02


def test_returns_at_lists_direct_and_multipath():
    sc = load_scene({
        "walls": [{"material": "metal", "points": [[-1, 1], [10, 1]]}],
        "targets": [{"kind": "corner_reflector", "position": [4.0, 0.0], "rcs_dbsm": 20}],
    })
    rets = Simulator(sc).returns_at(0.0, 0.0, 0.5, 0.0)
    kinds = {(r["kind"], r["source"]) for r in rets}
    assert ("direct", "target[0]") in kinds and ("multipath", "target[0]") in kinds
    assert any(abs(r["range_m"] - math.sqrt(20)) < 1e-6 for r in rets)


def test_laser_wall_at_3m_and_glass():
    sc = load_scene({"walls": [{"material": "brick", "points": [[3, -20], [3, 20]]}], "laser": {"beams": 181, "fov_deg": 180}})
    scan = Simulator(sc).laser_scan(0.0)
    assert scan.ranges_m[90] == pytest.approx(3.0, abs=0.05)
    sc = load_scene({
        "walls": [{"material": "glass", "points": [[3, -20], [3, 20]]}, {"material": "brick", "points": [[6, -40], [6, 40]]}],
        "laser": {"beams": 181, "fov_deg": 120},
    })
    scan = Simulator(sc).laser_scan(0.0)
    assert np.mean(scan.ranges_m > 4.0) > 0.8
