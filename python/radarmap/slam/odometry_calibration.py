"""Self-calibration of wheel odometry from the pose graph (docs/slam.md).

Uncalibrated wheels err systematically (Borenstein's UMBmark): a distance
scale error (tyre wear, load), a wheel-diameter mismatch that curves every
straight line (heading error per metre driven) and a wheelbase error that
over- or under-states every turn (heading error per radian turned). These do
not average away: on a long drive they are most of the dead-reckoning error,
and they put every loop-closure guess far from the truth.

Once loop closures have corrected the trajectory, the graph's steps between
consecutive anchors show what the odometry got wrong. A weighted least-squares
fit of those residuals to the three systematic terms — with a Gaussian prior
of the size such errors have on an uncalibrated robot, so that a trajectory
without loops leaves the calibration at zero — gives the correction, which
is applied to every odometry step, earlier and later ones alike (the error is
the robot's, not the step's). The fit and the graph are alternated: each
re-optimisation after a loop closure refines both (block coordinate descent
on the joint problem).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from radarmap.slam import poses as P
from radarmap.slam.graph import Constraint, PoseGraph


@dataclass(frozen=True)
class CalibrationPrior:
    """σ of the systematic errors on an uncalibrated differential-drive robot."""

    # Distance scale: tight, a wheel diameter measured once. The Lambda's loop closures hardly
    # observe it (with σ 2 % it wandered to −3 % on intel, the simulated truth −0.5 %).
    scale_frac: float = 0.003                 # distance scale error (fraction of the distance)
    curvature_rad_per_m: float = math.radians(0.5)  # heading error per metre driven (wheel-diameter mismatch)
    turn_frac: float = 0.03                   # heading error per radian turned (wheelbase error)

    def sigmas(self) -> np.ndarray:
        return np.array([self.scale_frac, self.curvature_rad_per_m, self.turn_frac])


@dataclass(frozen=True)
class OdometryCalibration:
    """A correction of odometry steps: distance × (1 + scale_frac); heading change ×
    (1 + turn_frac) + curvature_rad_per_m × signed distance."""

    scale_frac: float = 0.0
    curvature_rad_per_m: float = 0.0
    turn_frac: float = 0.0

    def vector(self) -> np.ndarray:
        return np.array([self.scale_frac, self.curvature_rad_per_m, self.turn_frac])

    def summary(self) -> dict[str, float]:
        return {"scale_frac": self.scale_frac, "curvature_deg_per_m": math.degrees(self.curvature_rad_per_m),
                "turn_frac": self.turn_frac}

    def apply(self, delta: np.ndarray) -> np.ndarray:
        """Corrected odometry steps, (n, 3) or (3,) x_m, y_m, θ_rad each in the frame of its start."""
        d = np.asarray(delta, dtype=np.float64)
        dist = _signed_distance(d)
        turn = d[..., 2] * (1 + self.turn_frac) + self.curvature_rad_per_m * dist
        # The chord of a step turns by half its heading change: a heading corrected by δ turns it by δ/2.
        half = 0.5 * (turn - d[..., 2])
        c, s = np.cos(half), np.sin(half)
        k = 1 + self.scale_frac
        x = k * (c * d[..., 0] - s * d[..., 1])
        y = k * (s * d[..., 0] + c * d[..., 1])
        return np.stack([x, y, P.wrap(turn)], axis=-1)


def _signed_distance(d: np.ndarray) -> np.ndarray:
    """Distance of each step, negative when it goes backwards."""
    return np.hypot(d[..., 0], d[..., 1]) * np.where(d[..., 0] < 0, -1.0, 1.0)


def refit(calibration: OdometryCalibration, raw: np.ndarray, graph_steps: np.ndarray, sigma_m: np.ndarray,
          sigma_rad: np.ndarray, prior: CalibrationPrior) -> OdometryCalibration:
    """The calibration that best explains `graph_steps` ((n, 3): the optimised
    relative poses of consecutive anchors) as corrected `raw` odometry steps
    ((n, 3)), given the steps' σ (n,) and the prior; one Gauss-Newton step from
    `calibration` (the problem is linear in the terms to first order)."""
    raw = np.asarray(raw, dtype=np.float64).reshape(-1, 3)
    g = np.asarray(graph_steps, dtype=np.float64).reshape(-1, 3)
    c = calibration.vector()
    pred = calibration.apply(raw)
    dist = _signed_distance(raw)
    # Heading: residual ≈ Δcurvature · distance + Δturn · raw turn.
    r_rad = P.wrap(g[:, 2] - pred[:, 2])
    a_rad = np.column_stack([np.zeros(len(raw)), dist, raw[:, 2]])
    # Distance: the graph step's length along the predicted step ≈ Δscale · raw distance.
    length = np.hypot(pred[:, 0], pred[:, 1])
    along = np.divide(pred[:, :2], length[:, None], out=np.zeros_like(pred[:, :2]), where=length[:, None] > 0)
    r_m = np.sum(g[:, :2] * along, axis=1) - length
    a_m = np.column_stack([np.abs(dist), np.zeros(len(raw)), np.zeros(len(raw))])
    a = np.vstack([a_rad / sigma_rad[:, None], a_m / sigma_m[:, None]])
    r = np.concatenate([r_rad / sigma_rad, r_m / sigma_m])
    info_prior = np.diag(1.0 / prior.sigmas() ** 2)
    # Minimise |A x − r|² + (c + x)ᵀ Λ (c + x): the prior is on the whole calibration.
    x = np.linalg.solve(a.T @ a + info_prior, a.T @ r - info_prior @ c)
    limit = 3 * prior.sigmas()
    s, k, t = np.clip(c + x, -limit, limit)
    return OdometryCalibration(float(s), float(k), float(t))


def recalibrate(graph: PoseGraph, links: list[tuple[int, np.ndarray, Constraint]], loops: list[Constraint],
                calibration: OdometryCalibration, prior: CalibrationPrior) -> OdometryCalibration:
    """Refit `calibration` to the graph's steps between its loop closures
    (outside them the graph is the odometry and says nothing) and correct every
    odometry constraint with the new fit. `links`: (node, raw odometry step
    from node − 1, its constraint). The caller re-optimises the graph."""
    if not links or not loops:
        return calibration
    lo, hi = min(c.i for c in loops), max(c.j for c in loops)
    inside = [(i, raw, c) for i, raw, c in links if lo < i <= hi]
    if not inside:
        return calibration
    est = graph.estimate
    raw = np.array([r for _, r, _ in inside])
    steps = P.between(np.array([est[i - 1] for i, _, _ in inside]), np.array([est[i] for i, _, _ in inside]))
    sigma_m = np.array([math.sqrt(c.cov[0, 0]) for _, _, c in inside])
    sigma_rad = np.array([math.sqrt(c.cov[2, 2]) for _, _, c in inside])
    new = refit(calibration, raw, steps, sigma_m, sigma_rad, prior)
    for _, r, c in links:
        c.delta = tuple(float(v) for v in new.apply(r))
    return new
