"""The OctoMap baseline (optional dependency pyoctomap==1.2.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from radarmap.mapping import Mapper
from radarmap.mapping.octomap_baseline import OCTOMAP_DEFAULTS, detections
from test_map_helpers import RANGE_M, measurement, profile


def test_detections_find_the_peaks_without_pyoctomap():
    d = detections(RANGE_M.astype(np.float64), profile([3.0, 7.0], seed=1), OCTOMAP_DEFAULTS)
    np.testing.assert_allclose(d, [3.0, 7.0], atol=1e-6)
    assert detections(RANGE_M.astype(np.float64), profile([], seed=1), OCTOMAP_DEFAULTS).size == 0


def test_octomap_wall_at_3m():
    pytest.importorskip("pyoctomap", reason="optional dependency: pip install pyoctomap==1.2.2")
    m = Mapper(resolution_m=0.1, algorithm="octomap")
    for s in range(10):
        m.integrate(measurement(0.0, 0.0, 0.0, targets_m=[3.0], seed=s))
    occ, known = m.occupancy(), m.layers()["known"]
    ox, oy = m.origin_xy_m

    def p(x, y):
        r, c = int(math.floor((y - oy) / 0.1)), int(math.floor((x - ox) / 0.1))
        return occ[r, c] if known[r, c] else None

    assert p(3.05, 0.05) > 0.9
    assert p(1.55, 0.05) < 0.2
    assert occ.shape[1] * 0.1 < 4.0  # nothing behind the wall
    assert m.params["prob_hit"] == 0.7 and m.params["prob_miss"] == 0.4
    assert m.stats["integrated"] == 10


def test_octomap_unknown_parameter_is_named():
    from radarmap.errors import InputError

    with pytest.raises(InputError, match="prob_hit"):
        Mapper(algorithm="octomap", prob_hti=0.7)
