"""Map-quality metrics of an occupancy map against a truth grid.

Cells are classified as in map_server: occupied p ≥ 0.65, free p ≤ 0.196
(known cells only). The map is resampled onto the truth grid by world
coordinates (nearest cell) when origins or resolutions differ. Distances are
between cell centres, in metres (exact Euclidean distance transform).

- recall: truth-occupied cells with an occupied map cell within `tol_m`
- precision: occupied map cells with a truth-occupied cell within `tol_m`
- holes: truth-occupied cells the map calls free with no occupied map cell within `tol_m`
- coverage: fraction of truth-known cells the map knows
- auc: ROC-AUC of the map's p(O) over cells known in both, truth occupied vs free
- chamfer_m: mean of the two mean nearest-neighbour distances between the occupied sets
With `trajectory_xy_m` and `near_m`, every count is restricted to cells within
`near_m` of the trajectory (the polyline through the poses).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from radarmap.errors import InputError
from radarmap.eval.grid import Grid, as_grid, resample_to

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196


@dataclass
class MapScores:
    recall: float
    precision: float
    f1: float
    holes: int
    hole_fraction: float
    coverage: float
    auc: float
    chamfer_m: float
    map_to_truth_m: float
    truth_to_map_m: float
    n_truth_occupied: int
    n_map_occupied: int
    n_cells_evaluated: int

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def distance_to_set_m(mask: np.ndarray, resolution_m: float) -> np.ndarray:
    """Distance of every cell centre to the nearest True cell (inf if none)."""
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return ndimage.distance_transform_edt(~mask) * resolution_m


def near_trajectory_mask(grid: Grid, trajectory_xy_m: np.ndarray, near_m: float) -> np.ndarray:
    """Cells whose centre lies within `near_m` of the trajectory polyline."""
    xy = np.asarray(trajectory_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        raise InputError("trajectory_xy_m: empty, expected (N, 2) positions")
    # densify the polyline to half-cell steps, then mark and dilate by distance
    seg = np.diff(xy, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (grid.resolution_m / 2)).astype(int))
    pts = [xy[:1]] + [xy[i] + np.linspace(0, 1, k + 1)[1:, None] * seg[i] for i, k in enumerate(n)]
    dense = np.concatenate(pts)
    r, c, inside = grid.cell_of(dense[:, 0], dense[:, 1])
    on = np.zeros(grid.shape, dtype=bool)
    on[r[inside], c[inside]] = True
    return distance_to_set_m(on, grid.resolution_m) <= near_m


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (Mann–Whitney U with tied ranks averaged)."""
    from scipy.stats import rankdata

    labels = np.asarray(labels, dtype=bool)
    n_pos, n_neg = int(labels.sum()), int((~labels).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    ranks = rankdata(scores)
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def evaluate_map(map_grid: Any, truth_grid: Any, *, tol_m: float = 0.2,
                 trajectory_xy_m: np.ndarray | None = None, near_m: float | None = None,
                 occupied_thresh: float = OCCUPIED_THRESH,
                 free_thresh: float = FREE_THRESH) -> MapScores:
    """Score `map_grid` against `truth_grid` (Grid objects, or dicts/objects with
    p, known, origin_xy_m, resolution_m)."""
    truth = as_grid(truth_grid)
    m = resample_to(as_grid(map_grid), truth)
    res = truth.resolution_m
    region = np.ones(truth.shape, dtype=bool)
    if trajectory_xy_m is not None and near_m is not None:
        region = near_trajectory_mask(truth, trajectory_xy_m, near_m)
    t_occ = truth.known & (truth.p >= occupied_thresh)
    t_free = truth.known & (truth.p <= free_thresh)
    m_occ = m.known & (m.p >= occupied_thresh)
    m_free = m.known & (m.p <= free_thresh)
    # distances use the full occupied sets so walls just outside the region still count
    d_to_map = distance_to_set_m(m_occ, res)
    d_to_truth = distance_to_set_m(t_occ, res)
    t_occ_r, m_occ_r = t_occ & region, m_occ & region
    n_t, n_m = int(t_occ_r.sum()), int(m_occ_r.sum())
    found = d_to_map[t_occ_r] <= tol_m + 1e-9
    right = d_to_truth[m_occ_r] <= tol_m + 1e-9
    recall = float(found.mean()) if n_t else float("nan")
    precision = float(right.mean()) if n_m else 0.0
    f1 = 2 * precision * recall / (precision + recall) if (precision + recall) > 0 else 0.0
    holes = int((t_occ_r & m_free & (d_to_map > tol_m + 1e-9)).sum())
    t_known_r = truth.known & region
    coverage = float((t_known_r & m.known).sum() / t_known_r.sum()) if t_known_r.any() else float("nan")
    labelled = region & m.known & (t_occ | t_free)
    auc = roc_auc(m.p[labelled], t_occ[labelled])
    m2t = float(d_to_truth[m_occ_r].mean()) if n_m else float("inf")
    t2m = float(d_to_map[t_occ_r].mean()) if n_t else float("nan")
    return MapScores(
        recall=recall, precision=precision, f1=float(f1), holes=holes,
        hole_fraction=holes / n_t if n_t else float("nan"), coverage=coverage, auc=auc,
        chamfer_m=0.5 * (m2t + t2m), map_to_truth_m=m2t, truth_to_map_m=t2m,
        n_truth_occupied=n_t, n_map_occupied=n_m, n_cells_evaluated=int(region.sum()),
    )


def consistency(map_a: Any, map_b: Any, *, tol_m: float = 0.3,
                occupied_thresh: float = OCCUPIED_THRESH,
                free_thresh: float = FREE_THRESH) -> dict[str, float]:
    """Self-consistency of real radar without ground truth: maps built from two
    disjoint halves of a drive, compared where both know the cells.

    Returns f1 (occupied sets within `tol_m` of each other, symmetric),
    agreement (fraction of cells labelled occupied/free by both on which they
    agree), chamfer_m (symmetric mean distance between occupied sets) and
    overlap (cells known in both / cells known in either).
    """
    a = as_grid(map_a)
    b = resample_to(as_grid(map_b), a)
    both = a.known & b.known
    either = a.known | b.known
    a_occ = a.known & (a.p >= occupied_thresh)
    b_occ = b.known & (b.p >= occupied_thresh)
    a_lab = a_occ | (a.known & (a.p <= free_thresh))
    b_lab = b_occ | (b.known & (b.p <= free_thresh))
    res = a.resolution_m
    d_a, d_b = distance_to_set_m(a_occ, res), distance_to_set_m(b_occ, res)
    a_in, b_in = a_occ & both, b_occ & both
    ra = float((d_b[a_in] <= tol_m + 1e-9).mean()) if a_in.any() else float("nan")
    rb = float((d_a[b_in] <= tol_m + 1e-9).mean()) if b_in.any() else float("nan")
    f1 = 2 * ra * rb / (ra + rb) if (ra + rb) > 0 else 0.0
    lab = both & a_lab & b_lab
    agreement = float((a_occ[lab] == b_occ[lab]).mean()) if lab.any() else float("nan")
    ch = 0.5 * (float(d_b[a_in].mean()) + float(d_a[b_in].mean())) if a_in.any() and b_in.any() \
        else float("inf")
    return {"f1": float(f1), "recall_a_in_b": ra, "recall_b_in_a": rb, "agreement": agreement,
            "chamfer_m": ch, "overlap": float(both.sum() / either.sum()) if either.any() else 0.0}
