"""Trajectory metrics: an estimated 2-D trajectory against a truth trajectory.

- **Absolute trajectory error (ATE)**: the estimate is rigidly aligned to the
  truth (rotation + translation, no scale; the closed-form least-squares
  solution of Horn 1987 / Umeyama 1991 on the positions), then the RMS, mean and
  maximum of the remaining position differences.
- **Relative drift, KITTI manner** (Geiger et al. 2012, devkit `evaluate_odometry`):
  for every start pose i and every sub-sequence length L, the first pose j whose
  distance along the *truth* path is ≥ L further on; the error of the estimated
  relative motion i→j against the true one, translation divided by the truth's
  path length from i to j (→ % per 100 m) and rotation divided by it
  (→ °/100 m), averaged over all (i, L). (KITTI divides by L itself; the path
  length is L plus at most one step, and for sparse poses — Oxford's 4 Hz
  scans on a short drive — dividing by it keeps a 1 % scale error at ≤ 1 %.) The
  lengths are KITTI's 100, 200, …, 800 m; the ones longer than the truth path are
  dropped, and when none fit (a short sequence), eight lengths at 10 %, 20 %, …,
  80 % of the path length are used instead — `lengths_m` and `lengths_rule` in
  the result say which.
- **Per-step relative pose error (RPE)**: the same error for consecutive poses
  (the per-scan registration error of radar odometry), RMS of its translation
  (m) and rotation (°).

Trajectories are (N, 4) rows t_s, x_m, y_m, theta_rad (or a
`radarmap.sources.Trajectory`). The estimate is compared at its own time
stamps, with the truth interpolated there (positions linearly, heading along
the shorter arc); estimate samples outside the truth's time span are dropped.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from radarmap.errors import InputError

KITTI_LENGTHS_M = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)
SHORT_FRACTIONS = tuple(k / 10 for k in range(1, 9))


def as_rows(traj: Any, name: str = "trajectory") -> np.ndarray:
    """(N, 4) float64 rows t_s, x_m, y_m, theta_rad, time strictly increasing."""
    a = traj.as_array() if hasattr(traj, "as_array") else np.asarray(traj, dtype=np.float64)
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 4:
        raise InputError(f"{name}: shape {a.shape}, expected (N, 4) rows t_s, x_m, y_m, theta_rad")
    if len(a) < 2:
        raise InputError(f"{name}: {len(a)} pose(s), expected at least 2")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name}: non-finite values, expected finite t_s, x_m, y_m, theta_rad")
    order = np.argsort(a[:, 0], kind="stable")
    a = a[order]
    keep = np.ones(len(a), dtype=bool)
    keep[1:] = np.diff(a[:, 0]) > 0  # repeated stamps: the first pose of each
    return a[keep]


def wrap_rad(a: np.ndarray | float) -> np.ndarray:
    """Angles into (−π, π]."""
    return -np.remainder(-np.asarray(a, dtype=np.float64) + math.pi, 2 * math.pi) + math.pi


def associate(est: Any, ref: Any) -> tuple[np.ndarray, np.ndarray]:
    """(est, ref) rows at the same times: the estimate's stamps inside the truth's
    time span, the truth interpolated there."""
    e, r = as_rows(est, "estimate"), as_rows(ref, "truth")
    inside = (e[:, 0] >= r[0, 0]) & (e[:, 0] <= r[-1, 0])
    if np.count_nonzero(inside) < 2:
        raise InputError(f"estimate: times {e[0, 0]:.3f}…{e[-1, 0]:.3f} s overlap the truth's "
                         f"{r[0, 0]:.3f}…{r[-1, 0]:.3f} s in {np.count_nonzero(inside)} pose(s), "
                         "expected both on one clock")
    e = e[inside]
    th = np.unwrap(r[:, 3])
    ri = np.column_stack([e[:, 0], np.interp(e[:, 0], r[:, 0], r[:, 1]), np.interp(e[:, 0], r[:, 0], r[:, 2]),
                          wrap_rad(np.interp(e[:, 0], r[:, 0], th))])
    return e, ri


def align_rigid_2d(src_xy: np.ndarray, dst_xy: np.ndarray) -> tuple[float, np.ndarray]:
    """(yaw_rad, t_xy_m) minimising Σ‖R(yaw)·src + t − dst‖² (Umeyama without scale)."""
    s, d = np.asarray(src_xy, dtype=np.float64), np.asarray(dst_xy, dtype=np.float64)
    ms, md = s.mean(axis=0), d.mean(axis=0)
    h = (s - ms).T @ (d - md)  # 2×2 cross-covariance
    # In 2-D the optimal rotation angle is closed-form: atan2 of the "sine" and "cosine" parts.
    yaw = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    c, sn = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -sn], [sn, c]])
    return yaw, md - rot @ ms


def apply_se2(yaw_rad: float, t_xy_m: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Rows t, x, y, θ moved by the rigid transform (yaw_rad, t_xy_m)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    out = rows.copy()
    out[:, 1] = c * rows[:, 1] - s * rows[:, 2] + t_xy_m[0]
    out[:, 2] = s * rows[:, 1] + c * rows[:, 2] + t_xy_m[1]
    out[:, 3] = wrap_rad(rows[:, 3] + yaw_rad)
    return out


def aligned_errors(est: Any, ref: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """(truth rows, estimate rows aligned onto them, position error per pose in m,
    alignment yaw rad, alignment translation m) after the rigid 2-D alignment."""
    e, r = associate(est, ref)
    yaw, t = align_rigid_2d(e[:, 1:3], r[:, 1:3])
    ea = apply_se2(yaw, t, e)
    return r, ea, np.hypot(ea[:, 1] - r[:, 1], ea[:, 2] - r[:, 2]), yaw, t


def absolute_trajectory_error(est: Any, ref: Any) -> dict[str, Any]:
    """ATE after the rigid 2-D alignment of the estimate onto the truth."""
    _, _, d, yaw, t = aligned_errors(est, ref)
    return {"ate_rms_m": float(np.sqrt(np.mean(d * d))), "ate_mean_m": float(d.mean()),
            "ate_max_m": float(d.max()), "ate_end_m": float(d[-1]), "poses": int(len(d)),
            "alignment_yaw_deg": math.degrees(yaw), "alignment_xy_m": [float(t[0]), float(t[1])]}


def _relative(rows: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Motion from pose i to pose j in pose i's frame: (K, 3) dx, dy, dθ."""
    dx, dy = rows[j, 1] - rows[i, 1], rows[j, 2] - rows[i, 2]
    c, s = np.cos(rows[i, 3]), np.sin(rows[i, 3])
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, wrap_rad(rows[j, 3] - rows[i, 3])])


def _motion_error(e: np.ndarray, r: np.ndarray, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation m, |rotation| rad) of inv(Δest)·Δtruth for the pairs (i, j)."""
    de, dr = _relative(e, i, j), _relative(r, i, j)
    c, s = np.cos(de[:, 2]), np.sin(de[:, 2])
    ex, ey = dr[:, 0] - de[:, 0], dr[:, 1] - de[:, 1]
    t_err = np.hypot(c * ex + s * ey, -s * ex + c * ey)
    return t_err, np.abs(wrap_rad(dr[:, 2] - de[:, 2]))


def path_length_m(rows: np.ndarray) -> np.ndarray:
    """Cumulative distance along the rows' positions (m), starting at 0."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2])))])


def drift_lengths(total_m: float, lengths_m: Any = None) -> tuple[list[float], str]:
    """The sub-sequence lengths to use for a path of `total_m` and the rule that chose them."""
    if lengths_m is not None:
        ls = [float(v) for v in lengths_m]
        if not ls or any(not (v > 0 and math.isfinite(v)) for v in ls):
            raise InputError(f"lengths_m: {lengths_m}, expected positive distances in m")
        return ls, "given"
    fit = [v for v in KITTI_LENGTHS_M if v <= total_m]
    if fit:
        return fit, "kitti"
    return [round(f * total_m, 3) for f in SHORT_FRACTIONS], "fractions of the path (shorter than 100 m)"


def relative_drift(est: Any, ref: Any, lengths_m: Any = None) -> dict[str, Any]:
    """KITTI-style drift: mean translation error in % of the distance and rotation
    error in °/100 m over sub-sequences of the given lengths (module docstring)."""
    e, r = associate(est, ref)
    dist = path_length_m(r)
    lengths, rule = drift_lengths(float(dist[-1]), lengths_m)
    t_all, r_all, per_length = [], [], {}
    for L in lengths:
        i = np.arange(len(r))
        j = np.searchsorted(dist, dist + L, side="left")
        ok = j < len(r)
        if not np.any(ok):
            continue
        te, re = _motion_error(e, r, i[ok], j[ok])
        seg = dist[j[ok]] - dist[i[ok]]  # ≥ L, by at most one step of the truth
        t_all.append(te / seg)
        r_all.append(re / seg)
        per_length[f"{L:g}"] = {"drift_pct": float(100 * np.mean(te / seg)),
                                "drift_deg_per_100m": float(math.degrees(np.mean(re / seg)) * 100),
                                "segments": int(np.count_nonzero(ok))}
    if not t_all:
        raise InputError(f"truth: path {dist[-1]:.2f} m long, shorter than every drift length {lengths}")
    ts, rs = np.concatenate(t_all), np.concatenate(r_all)
    return {"drift_pct": float(100 * ts.mean()), "drift_deg_per_100m": float(math.degrees(rs.mean()) * 100),
            "drift_segments": int(ts.size), "lengths_m": lengths, "lengths_rule": rule,
            "path_length_m": float(dist[-1]), "per_length": per_length}


def relative_pose_error(est: Any, ref: Any, step: int = 1) -> dict[str, Any]:
    """Per-step error of consecutive relative motions (`step` poses apart)."""
    e, r = associate(est, ref)
    if step < 1 or step >= len(e):
        raise InputError(f"step: {step}, expected 1 … {len(e) - 1} poses")
    i = np.arange(len(e) - step)
    te, re = _motion_error(e, r, i, i + step)
    return {"rpe_trans_rms_m": float(np.sqrt(np.mean(te * te))), "rpe_trans_mean_m": float(te.mean()),
            "rpe_rot_rms_deg": float(math.degrees(np.sqrt(np.mean(re * re)))),
            "rpe_steps": int(te.size), "rpe_step_poses": int(step)}


def trajectory_metrics(est: Any, ref: Any, lengths_m: Any = None) -> dict[str, Any]:
    """ATE, KITTI drift and per-step RPE of `est` against `ref` in one dict."""
    out = absolute_trajectory_error(est, ref)
    out.update(relative_drift(est, ref, lengths_m))
    out.update(relative_pose_error(est, ref))
    return out
