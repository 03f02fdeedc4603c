"""The SLAM's pose graph (GTSAM) and correlative matcher on synthetic data:
a planted wrong loop closure is outvoted by the robust kernel, a right one
pulls a drifted chain back, and the matcher finds a known offset of a room
and reports a covariance elongated along a corridor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.slam import poses as P
from radarmap.slam.graph import Constraint, PoseGraph
from radarmap.slam.matcher import LikelihoodGrid, MatcherParams, grids, match


def _square_loop(n_side: int = 10, step_m: float = 1.0) -> np.ndarray:
    """Poses around a square, returning to the start."""
    out = [np.zeros(3)]
    for k in range(4 * n_side):
        turn = math.pi / 2 if (k + 1) % n_side == 0 else 0.0
        out.append(P.compose(out[-1], np.array([step_m, 0.0, turn])))
    return np.array(out)


def _drifting_graph(truth: np.ndarray, kernel: str, seed: int = 3) -> tuple[PoseGraph, np.ndarray]:
    """Odometry with a heading bias of 1° per step and its true loop closure (last ↔ first)."""
    rng = np.random.default_rng(seed)
    g = PoseGraph(kernel=kernel)
    est = [truth[0]]
    cov = np.diag([0.05 ** 2, 0.05 ** 2, math.radians(1.5) ** 2])
    for k in range(1, len(truth)):
        d = P.between(truth[k - 1], truth[k]) + np.array([0, 0, math.radians(1.0)]) + rng.normal(0, 0.005, 3)
        est.append(P.compose(est[-1], d))
    for k, p in enumerate(est):
        g.add_node(k, p)
    for k in range(1, len(truth)):
        g.add(Constraint(k - 1, k, tuple(P.between(est[k - 1], est[k])), cov, "odometry", robust=False))
    loop_cov = np.diag([0.05 ** 2, 0.05 ** 2, math.radians(1.0) ** 2])
    g.add(Constraint(0, len(truth) - 1, tuple(P.between(truth[0], truth[-1])), loop_cov, "loop", robust=True))
    return g, np.array(est)


def _ate(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a[:, :2] - b[:, :2]) ** 2, axis=1))))


def test_a_true_loop_closure_removes_the_drift():
    truth = _square_loop()
    g, odo = _drifting_graph(truth, "cauchy")
    before = _ate(odo, truth)
    after = _ate(np.array([g.optimize()[k] for k in range(len(truth))]), truth)
    assert before > 1.0           # the biased odometry is far off by the end of the loop
    assert after < 0.35 * before  # the closure takes most of it away


@pytest.mark.parametrize("kernel", ["cauchy", "huber"])
def test_a_planted_wrong_loop_closure_is_rejected_by_the_robust_kernel(kernel):
    """As in a SLAM run: the true closure has been optimised in; then a wrong one arrives."""
    truth = _square_loop()
    wrong_cov = np.diag([0.05 ** 2, 0.05 ** 2, math.radians(1.0) ** 2])
    # Node 25 (far side of the 10 m square) claimed to sit 1 m beside node 5.
    wrong = Constraint(5, 25, (1.0, 0.0, 0.0), wrong_cov, "loop", robust=True)
    results = {}
    for k in (kernel, "none"):
        g, _ = _drifting_graph(truth, k)
        clean = np.array([g.optimize()[n] for n in range(len(truth))])
        g.add(wrong)
        results[k] = (clean, np.array([g.optimize()[n] for n in range(len(truth))]), g)
    clean, robust, g = results[kernel]
    _, plain, _ = results["none"]
    # Without a kernel the wrong closure folds the square. Cauchy's (the SLAM's) leaves the clean solution
    # nearly untouched and the closure standing far from the estimate: rejected. Huber's only bounds its pull.
    assert _ate(plain, clean) > 2.0
    if kernel == "cauchy":
        assert _ate(robust, clean) < 0.1 * _ate(plain, clean)
        assert g.whitened_error(wrong) > 10.0
    else:
        assert _ate(robust, clean) < 0.5 * _ate(plain, clean)


def test_graph_rejects_bad_input():
    with pytest.raises(InputError, match="kernel"):
        PoseGraph(kernel="tukey-ish")
    g = PoseGraph()
    g.add_node(0, (0, 0, 0))
    with pytest.raises(InputError, match="node 3"):
        g.add(Constraint(0, 3, (1, 0, 0), np.eye(3), "odometry", robust=False))


def _room_points(rng: np.random.Generator) -> np.ndarray:
    """Walls of an L-shaped room (8 × 5 m with a 2 m notch), densely sampled with 3 cm noise."""
    corners = [(0, 0), (8, 0), (8, 3), (6, 3), (6, 5), (0, 5), (0, 0)]
    pts = []
    for (x0, y0), (x1, y1) in zip(corners[:-1], corners[1:]):
        n = int(math.hypot(x1 - x0, y1 - y0) / 0.05)
        s = np.linspace(0, 1, n)
        pts.append(np.stack([x0 + s * (x1 - x0), y0 + s * (y1 - y0)], axis=1))
    p = np.concatenate(pts)
    return p + rng.normal(0, 0.03, p.shape)


def test_matcher_finds_a_known_offset_of_a_room():
    rng = np.random.default_rng(1)
    ref = _room_points(rng)
    true = np.array([0.37, -0.22, math.radians(2.5)])
    # The query: the room seen from a pose offset by `true`, i.e. points in that frame.
    query = P.transform_points(P.between(true, np.zeros(3)), _room_points(rng)[::3])
    mp = MatcherParams()
    fine, coarse = grids(ref, np.ones(len(ref)), mp, 2.0)
    r = match(fine, coarse, query, np.ones(len(query)), (0.0, 0.0, 0.0), 1.0, math.radians(6), mp)
    assert abs(r.pose[0] - true[0]) <= mp.cell_m
    assert abs(r.pose[1] - true[1]) <= mp.cell_m
    assert abs(r.pose[2] - true[2]) <= 2 * mp.step_rad
    assert r.fit > 0.9
    assert np.all(np.sqrt(np.diag(r.cov)[:2]) < 0.25)  # a room pins the match: σ well inside the ±1 m window


def test_matcher_covariance_is_long_along_a_corridor():
    rng = np.random.default_rng(2)
    s = np.linspace(-10, 10, 400)
    ref = np.concatenate([np.stack([s, np.full_like(s, 1.0)], 1), np.stack([s, np.full_like(s, -1.0)], 1)])
    ref += rng.normal(0, 0.03, ref.shape)
    query = ref[(np.abs(ref[:, 0]) < 3)][::2] + np.array([0.0, 0.15])
    mp = MatcherParams()
    fine = LikelihoodGrid(ref, np.ones(len(ref)), mp.cell_m, mp.sigma_m, 2.0)
    r = match(fine, None, query, np.ones(len(query)), (0.0, 0.0, 0.0), 0.5, math.radians(3), mp)
    sx, sy = math.sqrt(r.cov[0, 0]), math.sqrt(r.cov[1, 1])
    assert abs(r.pose[1] + 0.15) <= mp.cell_m  # across the corridor: found
    assert sx > 3 * sy                          # along it: the match slides, and says so


def test_a_revisit_driven_the_other_way_is_no_loop_candidate():
    from radarmap.slam.lambda_slam import loop_candidate

    here = np.array([0.0, 0.0, 0.0])
    old = np.array([[0.5, 0.0, np.pi],            # nearest, but driven the other way
                    [1.5, 0.2, np.radians(20)],   # same way, within the heading limit
                    [0.8, 0.1, np.radians(-40)],  # same way, turned too far
                    [5.0, 0.0, 0.0]])             # same way, too far
    assert loop_candidate(old, here, 4.0, np.radians(30)) == 1
    assert loop_candidate(old, here, 4.0, np.pi) == 0  # without the heading limit: the nearest
    assert loop_candidate(old[[0, 2, 3]], here, 4.0, np.radians(30)) is None
    # headings wrap: −179° and +179° are 2° apart
    assert loop_candidate(np.array([[0.5, 0.0, np.radians(179)]]), np.array([0.0, 0.0, np.radians(-179)]),
                          4.0, np.radians(30)) == 0


def test_a_loop_match_at_its_windows_edge_is_refused():
    from radarmap.slam.lambda_slam import inside_window

    guess = np.array([1.0, 2.0, np.radians(179)])
    assert inside_window(guess + [2.6, -2.6, 0.0], guess, 2.7, np.radians(18))
    assert not inside_window(guess + [2.8, 0.0, 0.0], guess, 2.7, np.radians(18))
    assert not inside_window(guess + [0.0, -2.8, 0.0], guess, 2.7, np.radians(18))
    assert not inside_window(guess + [0.0, 0.0, np.radians(19)], guess, 2.7, np.radians(18))
    assert inside_window(guess + [0.0, 0.0, np.radians(17)], guess, 2.7, np.radians(18))  # across ±180°
