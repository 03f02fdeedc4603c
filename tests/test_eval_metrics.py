import numpy as np
import pytest
from radarmap.eval import Grid, consistency, evaluate_map, roc_auc

RES = 0.1


def _room(shape=(60, 80), origin=(0.0, 0.0)):
    """Truth: a walled room, everything inside free, all known."""
    p = np.full(shape, 0.0)
    p[5, 5:75] = p[55, 5:75] = 1.0
    p[5:56, 5] = p[5:56, 74] = 1.0
    return Grid(p, np.ones(shape, bool), origin, RES)


def _copy(g, p=None, known=None):
    return Grid(g.p.copy() if p is None else p, g.known.copy() if known is None else known,
                g.origin_xy_m, g.resolution_m)


def test_perfect_map():
    t = _room()
    s = evaluate_map(_copy(t), t)
    assert s.recall == 1 and s.precision == 1 and s.f1 == 1
    assert s.holes == 0 and s.coverage == 1 and s.auc == 1 and s.chamfer_m == 0


def test_empty_map():
    t = _room()
    m = _copy(t, p=np.full(t.shape, 0.5), known=np.zeros(t.shape, bool))
    s = evaluate_map(m, t)
    assert s.recall == 0 and s.f1 == 0 and s.coverage == 0
    assert s.holes == 0  # unknown is not a hole: the map never called those cells free
    free_everywhere = _copy(t, p=np.zeros(t.shape))
    assert evaluate_map(free_everywhere, t).holes == int((t.p >= 0.65).sum())


@pytest.mark.parametrize("shift_cells, lost", [(1, False), (4, True)])
def test_shifted_map(shift_cells, lost):
    t = _room()
    m = _copy(t, p=np.roll(t.p, shift_cells, axis=1))
    s = evaluate_map(m, t, tol_m=0.2)
    if lost:  # vertical walls moved 0.4 m > tol: their cells are not found
        assert s.recall < 0.8 and s.precision < 0.8
    else:
        assert s.recall == 1


def test_gap_counts_exactly_the_gap_as_holes():
    t = _room()
    p = t.p.copy()
    p[55, 30:45] = 0.0  # a 1.5 m gap in the top wall, mapped as free
    s = evaluate_map(_copy(t, p=p), t, tol_m=0.2)
    # gap cells farther than 0.2 m (2 cells) from the remaining wall ends: 30+2 .. 44-2
    assert s.holes == 15 - 2 * 2
    assert s.precision == 1


def test_origin_and_resolution_alignment():
    t = _room()
    # the same map stored on a grid twice as fine, shifted origin by whole cells
    fine = np.kron(t.p, np.ones((2, 2)))
    padded = np.pad(fine, ((4, 0), (6, 0)), constant_values=0.0)
    m = Grid(padded, np.ones(padded.shape, bool), (-0.3, -0.2), RES / 2)
    s = evaluate_map(m, t)
    assert s.recall == 1 and s.precision == 1 and s.holes == 0


def test_auc_random_and_perfect():
    rng = np.random.default_rng(3)
    t = _room()
    assert evaluate_map(_copy(t), t).auc == 1.0
    rand = evaluate_map(_copy(t, p=rng.random(t.shape)), t).auc
    assert abs(rand - 0.5) < 0.05
    assert roc_auc(np.array([0.1, 0.9, 0.5, 0.5]), np.array([0, 1, 1, 0])) == pytest.approx(0.875)


def test_trajectory_restriction():
    t = _room()
    p = t.p.copy()
    p[5:56, 74] = 0.0  # right wall missing from the map
    m = _copy(t, p=p)
    everywhere = evaluate_map(m, t)
    # the robot drove only along the left wall: the right wall is out of the region
    near_left = evaluate_map(m, t, trajectory_xy_m=[[1.0, 1.0], [1.0, 5.0]], near_m=1.0)
    assert everywhere.recall < 1 and near_left.recall == 1
    assert near_left.n_cells_evaluated < everywhere.n_cells_evaluated


def test_chamfer_in_metres():
    t = _room()
    m = _copy(t, p=np.roll(t.p, 3, axis=0))  # horizontal walls 0.3 m up
    s = evaluate_map(m, t, tol_m=0.05)
    assert 0.05 < s.chamfer_m <= 0.3 + 1e-9


def test_consistency_of_halves():
    t = _room()
    left = _copy(t, known=np.zeros(t.shape, bool))
    left.known[:, :45] = True
    right = _copy(t, known=np.zeros(t.shape, bool))
    right.known[:, 35:] = True
    c = consistency(left, right)
    assert c["f1"] == 1 and c["agreement"] == 1 and c["chamfer_m"] == 0
    assert 0 < c["overlap"] < 1
    moved = _copy(right, p=np.roll(right.p, 6, axis=0))
    assert consistency(left, moved)["f1"] < 0.9


def test_a_map_built_in_a_rotated_frame_scores_on_the_truth_once_moved_back():
    """A map drawn in a frame turned by 20° and shifted (a drifted SLAM's) misses
    the truth's walls; moved by that rigid transform it finds them again."""
    from radarmap.eval.grid import moved_onto

    t = _room()
    yaw, shift = np.radians(20.0), (1.3, -0.7)
    # The map's frame: world = R(yaw)·map + shift, so each truth wall cell sits at R⁻¹(world − shift).
    rows, cols = np.nonzero(t.p >= 0.65)
    wx = t.origin_xy_m[0] + (cols + 0.5) * RES - shift[0]
    wy = t.origin_xy_m[1] + (rows + 0.5) * RES - shift[1]
    c, s = np.cos(yaw), np.sin(yaw)
    mx, my = c * wx + s * wy, -s * wx + c * wy
    m = Grid(np.full((160, 160), 0.5), np.zeros((160, 160), bool), (-4.0, -6.0), RES)
    r, k, inside = m.cell_of(mx, my)
    assert inside.all()
    m.p[r, k], m.known[r, k] = 1.0, True
    assert evaluate_map(m, t, tol_m=0.1).f1 < 0.3
    moved = moved_onto(m, t, yaw, shift)
    s = evaluate_map(moved, t, tol_m=0.1)
    assert s.recall > 0.95 and s.precision > 0.95
    # Turned the other way it is no better than unmoved.
    assert evaluate_map(moved_onto(m, t, -yaw, shift), t, tol_m=0.1).f1 < 0.3
