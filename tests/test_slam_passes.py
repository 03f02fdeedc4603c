"""Later SLAM passes (`passes`): the submaps replayed, their loops looked for
where the previous pass placed them. Given a good previous estimate, the
replay's closures correct an odometry that dead-reckons metres off."""

from __future__ import annotations

import numpy as np
import pytest
from radarmap.slam import lambda_slam as L


@pytest.fixture(scope="module")
def aces_drive(tmp_path_factory):
    from conftest import shared_data_path
    from radarmap.eval.truth import lidar_truth_map
    from radarmap.pipeline.carmen_scene import simulated_odometry
    from radarmap.pipeline.report.cases import RESOLUTION_M, Budget, carmen_drive
    from radarmap.pipeline.report.poses import SWEEP_DEG

    log = shared_data_path("carmen", "aces-corrected.log.gz")
    grid = lidar_truth_map(log, resolution_m=RESOLUTION_M)
    budget = Budget(scene_rate_hz=1, carmen_rate_hz=5.0, carmen_max_s=None, oxford_scans=1, scenes=(),
                    carmen=("aces",))
    ms, _ = carmen_drive(log, grid, budget, tmp_path_factory.mktemp("aces"), SWEEP_DEG)
    truth = np.array([[m.t_s, m.robot.x_m, m.robot.y_m, m.robot.theta_rad] for m in ms])
    return ms, truth, simulated_odometry(truth, "indoor", seed=2)[:, 1:4]


def _ate(poses: np.ndarray, truth: np.ndarray) -> float:
    from radarmap.eval.trajectory import absolute_trajectory_error

    return absolute_trajectory_error(np.column_stack([truth[:, 0], poses]), truth)["ate_rms_m"]


def test_a_pass_placed_by_the_true_trajectory_closes_the_loops_the_odometry_missed(aces_drive):
    ms, truth, odo = aces_drive
    p = L.SlamParams(passes=1)
    det = L.detect(ms, None, max_range_m=p.max_range_m, strongest=p.strongest, min_rel_power=p.min_rel_power)
    first = L._Slam(truth[:, 0], odo, det, p)
    for a, b in L._segments(truth[:, 0], odo, p):
        first.add_submap(a, b)
    one = L.finish(first)
    assert _ate(odo, truth) > 1.5 and _ate(one.poses, truth) > 1.0, "the odometry and one pass are metres off"
    # The same submaps, the same odometry: only where the loops are looked for differs.
    replay = L._result(L._replay(first, truth[one.anchor_index, 1:4]))
    assert replay.loops_accepted > one.loops_accepted
    assert _ate(replay.poses, truth) < 0.6


def test_passes_are_counted_and_one_pass_is_the_incremental_slam(aces_drive):
    ms, truth, odo = aces_drive
    one = L.run_slam(ms, odo, L.SlamParams(passes=1, alternatives=()))
    assert one.summary()["passes"] == 1 and one.pass_moves_m == []
    more = L.run_slam(ms, odo, L.SlamParams(passes=3, pass_tol_m=0.0, alternatives=()))
    s = more.summary()
    assert s["passes"] == 3 and len(s["pass_moves_m"]) == 2 and all(m > 0 for m in s["pass_moves_m"])
    assert more.poses.shape == one.poses.shape and np.all(np.isfinite(more.poses))
    # A tolerance larger than any move stops after the second pass.
    assert L.run_slam(ms, odo, L.SlamParams(passes=5, pass_tol_m=100.0, alternatives=())).summary()["passes"] == 2


@pytest.mark.parametrize("field, value", [("passes", 0), ("passes", 2.5), ("passes", True), ("pass_tol_m", -1.0)])
def test_bad_pass_parameters_name_the_field(field, value):
    from radarmap.errors import InputError

    with pytest.raises(InputError, match=rf"{field}: .* is invalid \(expected"):
        L.SlamParams(**{field: value})
