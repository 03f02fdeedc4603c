"""Correlative scan matching (Olson 2009) of weighted 2-D points against a
likelihood grid.

The reference (the map built so far) is a set of weighted points rasterised
into a grid of `cell_m` cells and blurred with a Gaussian of `sigma_m`: the
likelihood field L(p) ∈ [0, 1] (1 at the densest reflector evidence). A query
(a submap's points in its anchor frame) placed at pose x = (dx, dy, dθ) scores

    log p(z | x) = α · Σ_i w_i · log(ε + (1 − ε) · L(x ⊕ p_i))

(ε = `floor`: a point where the map has nothing costs log ε, not −∞; the
query's points are first merged per grid cell, weights summed; α =
`independent_points` / Σw: the points of one submap are far from independent —
neighbouring beams and arc samples see the same wall — so the whole submap
counts as that many independent observations). With a prior (the odometry's
prediction, covariance Σ) the posterior adds −½ dᵀ Σ⁻¹ d, d = x − guess.
Every pose of a regular window (translations on the grid, rotations
in `step_rad`) is scored exhaustively with numpy — first coarse (2 × the cell,
a blurrier field), then fine around the coarse best — and the posterior over
the fine window, p(x) ∝ exp(log p(z | x)), gives the estimate (its maximum)
and its covariance (Olson's: the second moment of the window's posterior about
the maximum), which is elongated along a corridor where the match slides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter

from radarmap._core import correlative_scores
from radarmap.errors import InputError


@dataclass(frozen=True)
class MatchResult:
    """Best pose of the query in the reference frame, (x_m, y_m, theta_rad); its
    3×3 covariance (m², rad²); `score` = mean log-likelihood per unit of point
    weight (log ε … 0); `fit` = weighted fraction of points on the map (L ≥ 0.5)."""

    pose: tuple[float, float, float]
    cov: np.ndarray
    score: float
    fit: float
    n_points: int


SATURATION_QUANTILE = 0.5
SATURATION_FLOOR = 0.01


class LikelihoodGrid:
    """The blurred reflector density of reference points (x, y, w)."""

    def __init__(self, xy_m: np.ndarray, weight: np.ndarray, cell_m: float, sigma_m: float, margin_m: float) -> None:
        if xy_m.ndim != 2 or xy_m.shape[1] != 2 or len(xy_m) == 0:
            raise InputError(f"reference points: shape {xy_m.shape} is invalid (expected (n ≥ 1, 2))")
        self.cell_m = float(cell_m)
        # The origin on the cell lattice, so a translation by whole cells moves a point by whole cells.
        lo = np.floor((xy_m.min(axis=0) - margin_m) / cell_m) * cell_m
        hi = xy_m.max(axis=0) + margin_m
        self.origin = lo
        shape = np.ceil((hi - lo) / cell_m).astype(int) + 1
        self.shape = (int(shape[0]), int(shape[1]))
        ij = np.floor((xy_m - lo) / cell_m).astype(np.int64)
        h = np.zeros(self.shape, dtype=np.float64)
        np.add.at(h, (ij[:, 0], ij[:, 1]), weight)
        h = gaussian_filter(h, sigma_m / cell_m, mode="constant")
        # Saturate early and softly: L = h / (h + h_med), h_med the median of the
        # cells that hold evidence. A wall seen once then counts nearly as much as
        # one driven past ten times (else a query is drawn to where the robot
        # lingered: turns, stops), and L still rises to the ridge of a wall.
        pos = h[h > SATURATION_FLOOR * float(h.max())] if h.size else h
        top = float(np.quantile(pos, SATURATION_QUANTILE)) if pos.size else 1.0
        f = h / (h + max(top, 1e-12))
        # The border cells stand for everything outside: nothing there.
        f[0, :] = f[-1, :] = 0.0
        f[:, 0] = f[:, -1] = 0.0
        self.field = f.ravel()
        self.nx, self.ny = self.shape

    def index(self, xy_m: np.ndarray) -> np.ndarray:
        """Flat cell index of points (−1 outside)."""
        ij = np.floor((xy_m - self.origin) / self.cell_m).astype(np.int64)
        ok = (ij[..., 0] >= 0) & (ij[..., 0] < self.nx) & (ij[..., 1] >= 0) & (ij[..., 1] < self.ny)
        return np.where(ok, ij[..., 0] * self.ny + ij[..., 1], -1)


@dataclass(frozen=True)
class MatcherParams:
    cell_m: float = 0.05          # fine likelihood grid cell = translation step (m)
    coarse_factor: int = 4        # the coarse level's cell and blur: this many × the fine ones
    sigma_m: float = 0.15         # blur of the reference points (m): the detections' spread on a wall
    floor: float = 0.02           # ε: likelihood of a point where the map has nothing
    independent_points: float = 30.0  # how many independent observations one query counts as
    step_rad: float = math.radians(0.5)  # fine rotation step


def _scores(grid: LikelihoodGrid, pts: np.ndarray, w: np.ndarray, thetas: np.ndarray, txs: np.ndarray,
            tys: np.ndarray, log_field: np.ndarray, group: int = 1) -> np.ndarray:
    """Σ w·log L for every (θ, tx, ty) of the window: (nθ, ntx, nty). With
    `group` > 1, each run of `group` points is one detection's arc, `w` has one
    weight per arc, and an arc scores its best point. Translations are whole
    cells (radarmap-grid's correlative.rs does the lookups)."""
    cell = grid.cell_m
    di = np.rint((txs - grid.origin[0]) / cell).astype(np.int64)
    dj = np.rint((tys - grid.origin[1]) / cell).astype(np.int64)
    return correlative_scores(np.ascontiguousarray(log_field, dtype=np.float64).reshape(grid.nx, grid.ny), cell,
                              np.ascontiguousarray(pts, dtype=np.float64), np.ascontiguousarray(w, dtype=np.float64),
                              np.ascontiguousarray(thetas, dtype=np.float64), di, dj, group)


def merge_points(pts: np.ndarray, w: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points merged per cell (weighted mean position, summed weight)."""
    ij = np.floor(pts / cell_m).astype(np.int64)
    key = ij[:, 0] * 1_000_003 + ij[:, 1]
    uniq, inv = np.unique(key, return_inverse=True)
    ws = np.bincount(inv, weights=w, minlength=len(uniq))
    x = np.bincount(inv, weights=w * pts[:, 0], minlength=len(uniq)) / np.maximum(ws, 1e-12)
    y = np.bincount(inv, weights=w * pts[:, 1], minlength=len(uniq)) / np.maximum(ws, 1e-12)
    return np.stack([x, y], axis=1), ws


def _window(center: float, half: float, step: float, snap: bool = False) -> np.ndarray:
    """center ± half in steps; `snap`: on the lattice of the step (translations, whole cells)."""
    n = int(math.ceil(half / step - 1e-9))
    if snap:
        center = round(center / step) * step
    return center + step * np.arange(-n, n + 1)


def _prior_logp(th, tx, ty, guess, prior_cov) -> np.ndarray | float:
    if prior_cov is None:
        return 0.0
    T, X, Y = np.meshgrid(th, tx, ty, indexing="ij")
    d = np.stack([X - guess[0], Y - guess[1], T - guess[2]], axis=-1)
    info = np.linalg.inv(np.asarray(prior_cov, dtype=np.float64))
    return -0.5 * np.einsum("...i,ij,...j->...", d, info, d)


def grids(xy_m: np.ndarray, weight: np.ndarray, params: "MatcherParams", margin_m: float
          ) -> tuple[LikelihoodGrid, LikelihoodGrid]:
    """The fine and the coarse likelihood grid of reference points (coarse:
    `coarse_factor` × the cell, blurred by the larger of σ and its cell)."""
    fine = LikelihoodGrid(xy_m, weight, params.cell_m, params.sigma_m, margin_m)
    cc = params.coarse_factor * params.cell_m
    return fine, LikelihoodGrid(xy_m, weight, cc, max(params.sigma_m, cc), margin_m)


def _posterior_cov(sc: np.ndarray, th, tx, ty, best: np.ndarray, cell_m: float, step_rad: float) -> np.ndarray:
    """Covariance of the window's posterior about `best` (Olson 2009, §IV-B), plus
    the lattice's own quantisation (a uniform cell: step²/12)."""
    p = np.exp(sc - sc.max())
    p /= p.sum()
    T, X, Y = np.meshgrid(th, tx, ty, indexing="ij")
    d = np.stack([X - best[0], Y - best[1], T - best[2]], axis=-1).reshape(-1, 3)
    cov = (d * p.reshape(-1, 1)).T @ d
    return cov + np.diag([cell_m ** 2 / 12, cell_m ** 2 / 12, step_rad ** 2 / 12])


def match(reference: LikelihoodGrid, coarse: LikelihoodGrid | None, pts: np.ndarray, w: np.ndarray,
          guess: tuple[float, float, float], window_m: float, window_rad: float,
          params: MatcherParams = MatcherParams(), prior_cov: np.ndarray | None = None,
          group: int = 1) -> MatchResult:
    """Best pose of points `pts` (n, 2, query frame) with weights `w` in the
    reference frame, searched within ±window_m, ±window_rad of `guess`; with
    `prior_cov` (3×3, world x, y, θ) the guess is a Gaussian prior as well.
    `group` > 1: `pts` are arcs of that many points (one detection each, `w`
    one weight per arc): a detection says a reflector lies somewhere on its
    arc, so it scores the arc's best point. Otherwise points are merged per cell."""
    if len(pts) == 0:
        raise InputError("query points: 0 points is invalid (expected ≥ 1)")
    pts, w = np.asarray(pts, dtype=np.float64), np.asarray(w, dtype=np.float64)
    if group > 1:
        if len(pts) != group * len(w):
            raise InputError(f"query points: {len(pts)} is invalid (expected {group} per weight, {group * len(w)})")
    else:
        pts, w = merge_points(pts, w, reference.cell_m)
    g0 = np.asarray(guess, dtype=np.float64)
    gx, gy, gth = (float(v) for v in g0)
    eps = params.floor
    wsum = float(w.sum())
    alpha = params.independent_points / wsum if wsum > 0 else 0.0
    if coarse is not None and (window_m > 3 * reference.cell_m or window_rad > 6 * params.step_rad):
        log_c = np.log(eps + (1 - eps) * coarse.field)
        step_c = 2 * params.step_rad
        th_c = _window(gth, window_rad, step_c)
        tx_c = _window(gx, window_m, coarse.cell_m, True)
        ty_c = _window(gy, window_m, coarse.cell_m, True)
        cp, cw = (pts, w) if group > 1 else merge_points(pts, w, coarse.cell_m)
        sc = alpha * _scores(coarse, cp, cw, th_c, tx_c, ty_c, log_c, group) \
            + _prior_logp(th_c, tx_c, ty_c, g0, prior_cov)
        k, a, b = np.unravel_index(int(np.argmax(sc)), sc.shape)
        gx, gy, gth = float(tx_c[a]), float(ty_c[b]), float(th_c[k])
        fine_m, fine_rad = 1.5 * coarse.cell_m, 1.5 * step_c
        # The window's ambiguity (a corridor lets the match slide) is in the coarse posterior over the whole window.
        cov_window = _posterior_cov(sc, th_c, tx_c, ty_c, np.array([gx, gy, gth]), coarse.cell_m, step_c)
    else:
        fine_m, fine_rad = window_m, window_rad
        cov_window = None
    log_f = np.log(eps + (1 - eps) * reference.field)
    th = _window(gth, fine_rad, params.step_rad)
    tx = _window(gx, fine_m, reference.cell_m, True)
    ty = _window(gy, fine_m, reference.cell_m, True)
    raw = _scores(reference, pts, w, th, tx, ty, log_f, group)
    sc = alpha * raw + _prior_logp(th, tx, ty, g0, prior_cov)
    k, a, b = np.unravel_index(int(np.argmax(sc)), sc.shape)
    best = np.array([tx[a], ty[b], th[k]])
    cov = _posterior_cov(sc, th, tx, ty, best, reference.cell_m, params.step_rad)
    if cov_window is not None:
        cov = cov + cov_window
    c, s = math.cos(best[2]), math.sin(best[2])
    placed = np.stack([best[0] + c * pts[:, 0] - s * pts[:, 1], best[1] + s * pts[:, 0] + c * pts[:, 1]], axis=1)
    idx = reference.index(placed)
    L = np.where(idx >= 0, reference.field[np.maximum(idx, 0)], 0.0)
    if group > 1:
        L = L.reshape(-1, group).max(axis=1)
    fit = float(w[L >= 0.5].sum() / wsum) if wsum > 0 else 0.0
    return MatchResult((float(best[0]), float(best[1]), float(best[2])), cov, float(raw[k, a, b] / wsum) if wsum else 0.0,
                       fit, int(len(pts)))
