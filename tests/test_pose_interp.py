"""The one pose interpolation (radarmap.pose_interp): between, beyond and across ±π."""

import math

import numpy as np
from radarmap.pose_interp import interpolate_poses

TRACK_T = np.array([0.0, 1.0, 3.0])
TRACK = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, math.pi / 2], [1.0, 2.0, math.pi / 2]])


def test_between_poses_it_is_linear_in_time():
    p = interpolate_poses(np.array([0.5, 2.0]), TRACK_T, TRACK)
    assert np.allclose(p, [[0.5, 0.0, math.pi / 4], [1.0, 1.0, math.pi / 2]])


def test_beyond_the_ends_it_clamps_or_continues_the_end_motion():
    t = np.array([-1.0, 4.0])
    assert np.allclose(interpolate_poses(t, TRACK_T, TRACK, beyond="clamp"), TRACK[[0, 2]])
    assert np.allclose(interpolate_poses(t, TRACK_T, TRACK, beyond="extrapolate"),
                       [[-1.0, 0.0, -math.pi / 2], [1.0, 3.0, math.pi / 2]])


def test_the_heading_turns_the_short_way_across_pi_and_is_wrapped():
    track = np.array([[0.0, 0.0, math.radians(170)], [0.0, 0.0, math.radians(-170)]])
    th = interpolate_poses(np.array([0.5]), np.array([0.0, 1.0]), track)[0, 2]
    assert abs(abs(th) - math.pi) < 1e-9  # through 180°, not through 0°


def test_integer_stamps_stay_exact_far_from_zero():
    t0 = 1_547_131_046_353_776  # µs since 1970, as Oxford's
    stamps = np.array([t0, t0 + 2], dtype=np.int64)
    p = interpolate_poses(np.array([t0 + 1], dtype=np.int64), stamps, np.array([[0.0, 0, 0], [2.0, 0, 0]]))
    assert p[0, 0] == 1.0


def test_a_single_pose_is_held():
    p = interpolate_poses(np.array([5.0, -5.0]), np.array([1.0]), np.array([[1.0, 2.0, 3.0]]))
    assert np.allclose(p, [[1.0, 2.0, 3.0]] * 2)
