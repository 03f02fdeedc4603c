"""The ground the robot drove over is free (radarmap.mapping.traversed)."""

from __future__ import annotations

import numpy as np
from radarmap.mapping.traversed import SensorPath, traversed_mask


def test_cells_within_the_radius_of_the_path_are_marked_and_jumps_are_not_joined():
    res = 0.1
    # 0 → 2 m along y = 0.55, then a jump to (5.05, 0.55): the gap is not the robot's
    path = np.array([[0.05, 0.55], [1.05, 0.55], [2.05, 0.55], [5.05, 0.55]])
    mask = traversed_mask(path, 0, 0, (20, 80), res, 0.2)
    xs = (np.arange(80) + 0.5) * res
    ys = (np.arange(20) + 0.5) * res
    row = np.argmin(np.abs(ys - 0.55))
    assert mask[row, (xs > 0.1) & (xs < 2.0)].all(), "the driven stretch is covered without gaps"
    assert not mask[row, (xs > 2.4) & (xs < 4.7)].any(), "the jump is not driven"
    assert mask[row, np.argmin(np.abs(xs - 5.05))]
    for y, expected in ((0.75, True), (0.95, False)):  # 0.2 m and 0.4 m off the path
        assert mask[np.argmin(np.abs(ys - y)), np.argmin(np.abs(xs - 1.05))] == expected
    assert not traversed_mask(path, 0, 0, (20, 80), res, 0.0).any(), "radius 0: off"


def test_the_path_keeps_only_usable_positions():
    p = SensorPath()
    p.add(np.array([[0.0, 0.0], [np.nan, 1.0], [2e6, 0.0], [1.0, 1.0]]))
    assert np.array_equal(p.snapshot(), [[0.0, 0.0], [1.0, 1.0]])
    assert SensorPath().snapshot().shape == (0, 2)
