"""Odometry errors against a truth trajectory: per-step motion errors and drift.

A local helper until radarmap.eval.trajectory (the odometry-model branch) lands.

- `step_errors`: for consecutive estimated poses i−1, i, the estimated motion
  Δ̂ = P̂ᵢ₋₁⁻¹P̂ᵢ against the truth's Δ = Pᵢ₋₁⁻¹Pᵢ (truth interpolated at the
  same times): translation error |t(Δ⁻¹Δ̂)| (m) and rotation error |yaw(Δ⁻¹Δ̂)| (rad).
- `drift`: KITTI's relative error. For every start pose i and every segment
  length L in `lengths_m`, the first pose j whose truth path length from i
  reaches L; error E = Δ_ij⁻¹ Δ̂_ij; translational drift = |t(E)| / L · 100 %,
  rotational = |yaw(E)| / L (deg per 100 m). The means over all such segments
  are returned. KITTI uses L = 100…800 m; a short sequence uses what fits.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from radarmap.errors import InputError
from radarmap.pose_interp import interpolate_poses as shared_interpolate_poses
from radarmap.slam import se2


def interpolate_poses(t_s: np.ndarray, truth_t_s: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Truth poses (N,3) at times `t_s` (linear in x, y and unwrapped yaw; no extrapolation)."""
    if np.any(t_s < truth_t_s[0] - 1e-9) or np.any(t_s > truth_t_s[-1] + 1e-9):
        raise InputError(f"times: {t_s.min():.6f}…{t_s.max():.6f} s reach beyond the truth's "
                         f"{truth_t_s[0]:.6f}…{truth_t_s[-1]:.6f} s (expected inside)")
    return shared_interpolate_poses(t_s, truth_t_s, truth, beyond="clamp")


def step_errors(est: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation error m, rotation error rad) of each consecutive motion, N−1 each."""
    d_est = se2.between(est[:-1], est[1:])
    d_true = se2.between(truth[:-1], truth[1:])
    e = se2.between(d_true, d_est)
    return np.hypot(e[:, 0], e[:, 1]), np.abs(e[:, 2])


class Drift(NamedTuple):
    translation_percent: float      # % of the distance travelled
    rotation_deg_per_100m: float
    segments: int
    lengths_m: tuple[float, ...]


def drift(est: np.ndarray, truth: np.ndarray, lengths_m: tuple[float, ...]) -> Drift:
    """KITTI-style relative drift over segments of the given lengths (see the module docstring)."""
    steps = np.hypot(*np.diff(truth[:, :2], axis=0).T)
    dist = np.concatenate([[0.0], np.cumsum(steps)])
    t_err, r_err, used = [], [], []
    for i in range(len(truth)):
        for length in lengths_m:
            j = int(np.searchsorted(dist, dist[i] + length))
            if j >= len(truth):
                continue
            e = se2.between(se2.between(truth[i], truth[j]), se2.between(est[i], est[j]))
            t_err.append(np.hypot(e[0], e[1]) / length)
            r_err.append(abs(e[2]) / length)
            used.append(length)
    if not t_err:
        raise InputError(f"lengths_m: {list(lengths_m)} are all longer than the trajectory "
                         f"({dist[-1]:.2f} m); expected at least one that fits")
    return Drift(100.0 * float(np.mean(t_err)), float(np.degrees(np.mean(r_err))) * 100.0,
                 len(t_err), tuple(sorted(set(used))))
