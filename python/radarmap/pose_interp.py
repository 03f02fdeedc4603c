"""Poses (x_m, y_m, θ_rad) at given times from a timed track: the one
interpolation every reader and metric uses (docs/conventions.md: θ wraps to
[−π, π))."""

from __future__ import annotations

from typing import Literal

import numpy as np

Beyond = Literal["clamp", "extrapolate"]


def interpolate_poses(t: np.ndarray, pose_t: np.ndarray, poses: np.ndarray,
                      beyond: Beyond = "extrapolate") -> np.ndarray:
    """(N, 3) poses at times `t`, linear in time between the track's poses
    (`pose_t` ascending, `poses` (M, 3)), the heading unwrapped along the track
    (the shorter way round between neighbours) and the result wrapped.
    Beyond the track's ends: `clamp` keeps the end pose, `extrapolate`
    continues the end segment's motion (callers limit how far). Integer
    stamps (µs, ns) stay exact: times are taken relative to the first pose."""
    tp = np.asarray(pose_t)
    rel = (np.asarray(t) - tp[0]).astype(np.float64).reshape(-1)
    tp = (tp - tp[0]).astype(np.float64)
    p = np.array(poses, dtype=np.float64).reshape(-1, 3)
    p[:, 2] = np.unwrap(p[:, 2])
    if len(tp) == 1:
        out = np.repeat(p[:1], len(rel), axis=0)
    else:
        seg = np.clip(np.searchsorted(tp, rel, side="right") - 1, 0, len(tp) - 2)
        span = tp[seg + 1] - tp[seg]
        w = np.divide(rel - tp[seg], span, out=np.zeros_like(rel), where=span > 0)
        if beyond == "clamp":
            w = np.clip(w, 0.0, 1.0)
        out = p[seg] + w[:, None] * (p[seg + 1] - p[seg])
    out[:, 2] = np.remainder(out[:, 2] + np.pi, 2 * np.pi) - np.pi
    return out
