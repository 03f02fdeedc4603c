"""Self-calibration of the odometry's systematic errors (radarmap.slam.odometry_calibration)."""

import math

import numpy as np
import pytest
from radarmap.slam import poses as P
from radarmap.slam.graph import Constraint, PoseGraph
from radarmap.slam.odometry_calibration import CalibrationPrior, OdometryCalibration, recalibrate, refit


def test_a_scale_error_lengthens_a_straight_step_and_a_curvature_bends_it():
    straight = np.array([100.0, 0.0, 0.0])
    assert OdometryCalibration(scale_frac=0.01).apply(straight) == pytest.approx([101.0, 0.0, 0.0])
    bent = OdometryCalibration(curvature_rad_per_m=0.01).apply(np.array([2.0, 0.0, 0.0]))
    # 2 m at 0.01 rad/m: the heading turns by 0.02 rad, the chord by half of it.
    assert bent[2] == pytest.approx(0.02)
    assert math.atan2(bent[1], bent[0]) == pytest.approx(0.01)
    assert math.hypot(bent[0], bent[1]) == pytest.approx(2.0)


def test_a_wheelbase_error_scales_every_turn_and_a_backward_step_curves_the_other_way():
    turn = OdometryCalibration(turn_frac=0.05).apply(np.array([0.0, 0.0, 1.0]))
    assert turn[2] == pytest.approx(1.05)
    back = OdometryCalibration(curvature_rad_per_m=0.01).apply(np.array([-2.0, 0.0, 0.0]))
    assert back[2] == pytest.approx(-0.02)


def _drive(n: int, seed: int) -> np.ndarray:
    """Raw odometry steps of a robot driving ~2 m steps with turns either way."""
    rng = np.random.default_rng(seed)
    dist = rng.uniform(0.5, 2.0, n)
    turn = rng.choice([0.0, 0.0, math.pi / 2, -math.pi / 2, 0.3], n) + rng.normal(0, 0.02, n)
    return np.column_stack([dist * np.cos(turn / 2), dist * np.sin(turn / 2), turn])


def test_refit_recovers_systematic_errors_from_a_corrected_graph():
    true = OdometryCalibration(scale_frac=-0.008, curvature_rad_per_m=math.radians(0.2), turn_frac=0.015)
    raw = _drive(300, seed=3)
    graph_steps = true.apply(raw)  # the graph after loop closures: the true steps
    sigma_m, sigma_rad = np.full(300, 0.03), np.full(300, math.radians(1.5))
    c = OdometryCalibration()
    prior = CalibrationPrior(scale_frac=0.02)  # wider than the default's 0.3 %, which would hold the scale back
    for _ in range(3):
        c = refit(c, raw, graph_steps, sigma_m, sigma_rad, prior)
    assert c.scale_frac == pytest.approx(true.scale_frac, abs=5e-4)
    assert c.curvature_rad_per_m == pytest.approx(true.curvature_rad_per_m, abs=math.radians(0.01))
    assert c.turn_frac == pytest.approx(true.turn_frac, abs=1e-3)


def test_a_graph_that_is_the_odometry_leaves_the_calibration_at_zero():
    raw = _drive(200, seed=4)
    c = refit(OdometryCalibration(), raw, raw, np.full(200, 0.03), np.full(200, 0.02), CalibrationPrior())
    assert np.allclose(c.vector(), 0.0, atol=1e-12)


def test_a_term_the_drive_cannot_show_stays_at_its_prior_and_a_wild_fit_is_bounded():
    raw = _drive(200, seed=5)
    raw[:, 1:] = 0.0  # straight steps only: the wheelbase (turn) error is not observable
    true = OdometryCalibration(curvature_rad_per_m=math.radians(0.3))
    c = refit(OdometryCalibration(), raw, true.apply(raw), np.full(200, 0.03), np.full(200, 0.02),
              CalibrationPrior())
    assert c.turn_frac == pytest.approx(0.0, abs=1e-9)
    assert c.curvature_rad_per_m == pytest.approx(true.curvature_rad_per_m, rel=0.05)
    # A graph that claims every step turned 10°/m more than the wheels said: clipped to 3 σ of the prior.
    wild = raw.copy()
    wild[:, 2] += math.radians(10) * raw[:, 0]
    prior = CalibrationPrior()
    c = refit(OdometryCalibration(), raw, wild, np.full(200, 0.03), np.full(200, 0.02), prior)
    assert c.curvature_rad_per_m == pytest.approx(3 * prior.curvature_rad_per_m)



def _laps(n_laps: int, side_steps: int = 5, step_m: float = 2.0) -> np.ndarray:
    """Raw odometry steps of laps around a 10 m square (2 m steps, a 90° turn at each corner)."""
    one = [np.array([step_m, 0.0, math.pi / 2 if (k + 1) % side_steps == 0 else 0.0]) for k in range(4 * side_steps)]
    return np.array(one * n_laps)


def test_loop_closures_and_recalibration_recover_a_curving_odometry():
    """Three laps of a square; the wheels curve every metre by 0.3° and understate turns
    by 2 %. True loop closures on each lap (as the SLAM adds them: translation only,
    heading σ 45°) and alternating refits: the calibration converges to the heading
    the wheels lose per lap (on a square, a per-metre and a per-turn error of the
    same lap total look alike to the loops), and the drive after the last closure,
    which no loop corrects, follows the truth."""
    wheels = OdometryCalibration(curvature_rad_per_m=math.radians(0.3), turn_frac=-0.02)
    raw = _laps(3)
    raw = np.vstack([raw, raw[:8]])            # and 16 m beyond the last closure
    true_steps = wheels.apply(raw)             # what the robot really did
    truth, odo = [np.zeros(3)], [np.zeros(3)]
    for t, r in zip(true_steps, raw):
        truth.append(P.compose(truth[-1], t))
        odo.append(P.compose(odo[-1], r))
    truth, odo = np.array(truth), np.array(odo)
    g = PoseGraph()
    for k, pose in enumerate(odo):
        g.add_node(k, pose)
    links = []
    for k, r in enumerate(raw, start=1):
        d = float(np.hypot(r[0], r[1]))
        s_m, s_rad = 0.02 + 0.02 * d, math.radians(0.5) * (1 + d) + 0.02 * abs(r[2])
        c = Constraint(k - 1, k, tuple(r), np.diag([s_m ** 2, s_m ** 2, s_rad ** 2]), "odometry", robust=False)
        g.add(c)
        links.append((k, r, c))
    lap = 20
    loops = []
    for k in range(lap, 3 * lap + 1, 2):       # every other node of laps 2 and 3 revisits lap 1 or 2
        c = Constraint(k - lap, k, tuple(P.between(truth[k - lap], truth[k])),
                       np.diag([0.05 ** 2, 0.05 ** 2, math.radians(45) ** 2]), "loop", robust=True)
        g.add(c)
        loops.append(c)
    g.optimize()
    end_before = np.hypot(*(np.asarray(g.estimate[len(raw)])[:2] - truth[-1, :2]))
    c = OdometryCalibration()
    for _ in range(20):
        c = recalibrate(g, links, loops, c, CalibrationPrior())
        g.optimize()
    end_after = np.hypot(*(np.asarray(g.estimate[len(raw)])[:2] - truth[-1, :2]))

    def per_lap_rad(k: OdometryCalibration) -> float:
        return k.curvature_rad_per_m * 40.0 + k.turn_frac * 2 * math.pi

    assert per_lap_rad(c) == pytest.approx(per_lap_rad(wheels), rel=0.15)
    assert end_before > 0.3              # without the calibration the unclosed end drifts off
    assert end_after < 0.5 * end_before  # with it, it follows the truth


def test_a_wall_along_a_drive_with_a_curving_odometry_is_straight_in_its_submap_once_calibrated():
    # The robot drives 4 m straight along x and sees a wall 2 m to its left
    # in every measurement; its odometry curves by 0.05 rad/m. From the raw
    # odometry the submap's wall points bend; with the calibration that
    # undoes the curvature they lie on the straight line y = 2 m again —
    # the submap points follow the corrected odometry, as the trajectory does.
    from radarmap.slam.detections import Detections
    from radarmap.slam.lambda_slam import SlamParams, _Slam

    kappa, n = 0.05, 41
    d = np.linspace(0.0, 4.0, n)
    th = kappa * d
    odo = np.column_stack([np.sin(th) / kappa, (1 - np.cos(th)) / kappa, th])
    det = Detections(np.arange(n + 1, dtype=np.int64), np.tile([0.0, 2.0], (n, 1)), np.ones(n), 1, np.ones(n))
    s = _Slam(np.linspace(0.0, 4.0, n), odo, det, SlamParams(calibrate_odometry=True))
    s.add_submap(0, n)
    bent = s.points[0][0]
    assert np.max(np.abs(bent[:, 1] - 2.0)) > 0.2
    s.use_calibration(OdometryCalibration(curvature_rad_per_m=-kappa))
    straight = s.points[0][0]
    # (The correction measures distance by the chord, not the arc: 0.7 mm at 4 m.)
    assert np.max(np.abs(straight[:, 1] - 2.0)) < 2e-3
    # Distances along the arc become chords: (κ·4 m)²/24 shorter, 7 mm.
    assert straight[-1, 0] == pytest.approx(4.0, abs=0.01)
