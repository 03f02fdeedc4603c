"""The cross-check between passes (radarmap.slam.cross_check) and the SLAM's
choice among runs by it: on the built-in `indoor` drive (61 s, the robot
round the same room), a trajectory with one stretch moved off agrees less
with its other passes than the true one; run_slam keeps the run that agrees
best, whichever of its runs that is, and reports every run's agreement."""

from __future__ import annotations

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.measurement import Measurement
from radarmap.slam import lambda_slam as L
from radarmap.slam.cross_check import PassCheck, boresight_range_m

CHUNK_S = 15.0


@pytest.fixture(scope="module")
def indoor():
    from radarmap.sim import Simulator, builtin_scene

    ms = [r for r in Simulator(builtin_scene("indoor"), seed=1).run() if isinstance(r, Measurement)]
    truth = np.array([[m.robot.x_m, m.robot.y_m, m.robot.theta_rad] for m in ms])
    return ms, truth


def _moved(ms, poses: np.ndarray, chunk: int, dx_m: float) -> np.ndarray:
    """`poses` with the measurements of chunk `chunk` moved dx_m along x."""
    t = np.array([m.t_s for m in ms])
    out = poses.copy()
    out[(t - t[0]) // CHUNK_S == chunk, 0] += dx_m
    return out


def test_a_stretch_moved_off_agrees_less_with_the_other_passes(indoor):
    ms, truth = indoor
    check = PassCheck(ms)
    true = check.agreement(truth, CHUNK_S, tol_m=0.3)
    assert true.chunks == 5 and true.checked > 1000
    for dx_m in (0.6, 1.0):
        moved = check.agreement(_moved(ms, truth, 2, dx_m), CHUNK_S, tol_m=0.3)
        assert moved.share < true.share - 0.05, (dx_m, moved, true)


def test_the_boresight_meets_a_wall_where_it_is():
    from radarmap.eval.grid import Grid

    occupied = np.zeros((40, 100))
    occupied[:, 73] = 1.0  # a wall x ∈ [7.3, 7.4) m on 0.1 m cells from the origin
    grid = Grid(occupied, np.ones_like(occupied, dtype=bool), (0.0, 0.0), 0.1)
    # From (1, 2): looking along +x, the wall is 6.3 m ahead; looking along −x there is none.
    range_m = boresight_range_m(np.array([[1.0, 2.0], [1.0, 2.0]]), np.array([0.0, np.pi]), grid, 10.0)
    assert abs(range_m[0] - 6.3) <= 0.05 and range_m[1] == np.inf


def test_the_sensor_is_placed_by_its_mount_and_pan(indoor):
    """The check's sensor positions and boresights are the measurements' own (Measurement.sensor_xy_m, bearing_rad)."""
    from dataclasses import replace

    from radarmap.measurement import SensorMount

    ms, truth = indoor
    # Mounted off the robot's centre (the built-in scene's sensor sits on it), turned, panning as recorded.
    ms = [replace(m, mount=SensorMount(x_m=0.3, y_m=-0.1, yaw_rad=1.2)) for m in ms[:200]]
    xy, bearing = PassCheck(ms)._sensor(truth[:200], np.arange(200))
    assert np.allclose(xy, [m.sensor_xy_m for m in ms]) and np.allclose(bearing, [m.bearing_rad for m in ms])
    assert np.abs(xy - truth[:200, :2]).max() > 0.25


@pytest.mark.parametrize("spoiled", [0, 1])
def test_run_slam_keeps_the_run_whose_passes_agree_best(indoor, monkeypatch, spoiled):
    """Two runs, one of them (the default, or the alternative) with a stretch
    moved 1 m off: the other one is kept, and both are reported."""
    ms, truth = indoor
    real = L._run_once
    calls: list[int] = []

    def run_once(ms_, t, odo, p, carving_params, detections):
        result = real(ms_, t, odo, p, carving_params, detections)
        calls.append(len(calls))
        if calls[-1] == spoiled:
            result.poses = _moved(ms, result.poses, 2, 1.0)
        return result

    monkeypatch.setattr(L, "_run_once", run_once)
    params = L.SlamParams(alternatives=({"kernel_k": 2.0},), check_chunk_s=CHUNK_S)
    result = L.run_slam(ms, truth, params)
    checks = result.summary()["cross_check"]
    assert [c["changed"] for c in checks] == [{}, {"kernel_k": 2.0}]
    assert [c["chosen"] for c in checks] == [spoiled == 1, spoiled == 0]
    assert checks[spoiled]["agreement"] < checks[1 - spoiled]["agreement"]
    assert result.params["chosen"] == checks[1 - spoiled]["changed"]
    # `radarmap map --poses slam` says which run it kept.
    from radarmap.commands.map import slam_line

    assert f"of 2 runs kept {'the defaults' if spoiled else 'kernel_k 2'}," in slam_line(result.summary())


def test_a_drive_shorter_than_the_check_is_one_run(indoor):
    ms, truth = indoor
    result = L.run_slam(ms, truth, L.SlamParams(check_chunk_s=60.0))
    assert result.cross_check == [] and "chosen" not in result.params


@pytest.mark.parametrize("values, field", [
    ({"alternatives": ({"no_such_field": 1},)}, "alternatives"),
    ({"alternatives": ({"alternatives": ()},)}, "alternatives"),
    ({"alternatives": ("loop_radius_m",)}, "alternatives"),
    ({"alternatives": ({"passes": 0},)}, r"alternatives\[0\]: passes"),
    ({"check_tol_m": 0.0}, "check_tol_m"),
    ({"check_chunk_s": -5.0}, "check_chunk_s"),
    ({"check_min_chunks": 2}, "check_min_chunks"),
])
def test_bad_choice_parameters_name_the_field(values, field):
    with pytest.raises(InputError, match=rf"{field}(\[0\])?: .* is invalid \(expected"):
        L.SlamParams(**values)
