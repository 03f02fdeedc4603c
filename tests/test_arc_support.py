"""Arc intersection within a submap (radarmap.slam.arc_support)."""

import math

import numpy as np
from radarmap.slam.arc_support import sharpen_arcs

BEAM_RAD = math.radians(26)
ARC = 9


def _arcs(sensors: np.ndarray, reflector: np.ndarray) -> np.ndarray:
    """The arc (ARC points across the beam, pointing +y) of each sensor's echo from the reflector."""
    frac = np.linspace(-0.5, 0.5, ARC)
    out = []
    for s in sensors:
        r = float(np.hypot(*(reflector - s)))
        ang = math.pi / 2 + BEAM_RAD * frac
        out.append(np.column_stack([s[0] + r * np.cos(ang), s[1] + r * np.sin(ang)]))
    return np.concatenate(out)


def test_arcs_of_one_reflector_seen_from_a_stretch_of_driving_close_in_on_it():
    reflector = np.array([0.3, 4.0])
    sensors = np.column_stack([np.linspace(-0.5, 1.1, 13), np.zeros(13)])  # the reflector within every beam
    pts = _arcs(sensors, reflector)
    owner = np.repeat(np.arange(13), ARC)
    out, w = sharpen_arcs(pts, np.ones(len(pts)), owner, ARC, cell_m=0.1, keep=0.9)
    before = np.hypot(*(pts - reflector).T)
    after = np.hypot(*(out - reflector).T)
    assert before.max() > 0.8             # an arc spans ±0.9 m at 4 m
    assert np.median(after) < 0.25        # the kept points close in on the reflector
    assert np.median(after) < 0.5 * np.median(before)
    assert after.max() < 0.5 * before.max()
    assert out.shape == pts.shape


def test_an_arc_no_other_measurement_supports_is_left_whole():
    pts = _arcs(np.array([[0.0, 0.0]]), np.array([0.0, 4.0]))
    far = _arcs(np.array([[20.0, 0.0]]), np.array([20.0, 3.0]))
    both = np.concatenate([pts, far])
    out, w = sharpen_arcs(both, np.ones(len(both)), np.repeat([0, 1], ARC), ARC, cell_m=0.1, keep=0.5)
    assert np.array_equal(out, both) and np.all(w == 1.0)
