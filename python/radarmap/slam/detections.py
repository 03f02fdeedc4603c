"""Radar measurements → weighted reflector points in the robot frame.

The detections are the arc-carving front end's (radarmap.mapping.carving:
OS-CFAR on the raw IF, or on the profile when a log has no raw IF). A
detection at range r is not a point: the reflector lies somewhere on the arc
of the 26° beam. A wall seen within the beam returns from the foot of its
normal, where the arc is tangent to it, so the arc hugs the wall there: each
detection becomes `arc_points` points across the beam, weighted by a Gaussian
beam pattern (σ = beam / 4) times the echo's weight (its power relative to the
strongest echo of its measurement, as the mapper weighs it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from radarmap.mapping.carving import CarvingBackend, echo_weights, peak_per_measurement
from radarmap.measurement import Measurement

CHUNK = 512


@dataclass
class Detections:
    """Per measurement k, its points are rows offsets[k]:offsets[k+1] of xy_m
    (robot frame) and w; every `arc` consecutive points are one detection's arc,
    whose echo weight is echo_w[row // arc]."""

    offsets: np.ndarray
    xy_m: np.ndarray
    w: np.ndarray
    arc: int = 1
    echo_w: np.ndarray | None = None

    def count(self) -> np.ndarray:
        return np.diff(self.offsets)


def empty_detections(arc: int = 1) -> Detections:
    return Detections(np.zeros(1, dtype=np.int64), np.zeros((0, 2)), np.zeros(0), arc, np.zeros(0))


def append_detections(a: Detections, b: Detections) -> Detections:
    """The detections of a's measurements followed by b's (the same arc size)."""
    if len(a.offsets) > 1 and len(b.offsets) > 1 and a.arc != b.arc:
        raise ValueError(f"arc: {b.arc} points per detection cannot follow {a.arc}")
    arc = b.arc if len(b.offsets) > 1 else a.arc
    ea = a.echo_w if a.echo_w is not None else np.zeros(0)
    eb = b.echo_w if b.echo_w is not None else np.zeros(0)
    return Detections(np.concatenate([a.offsets, a.offsets[-1] + b.offsets[1:]]), np.concatenate([a.xy_m, b.xy_m]),
                      np.concatenate([a.w, b.w]), arc, np.concatenate([ea, eb]))


def front_end_batches(ms: Sequence[Measurement], backend: CarvingBackend):
    """(a, b, targets) for runs ms[a:b] of consecutive measurements the front
    end takes as one batch: the arc-carving front end's detections (offsets
    per measurement, range_m, sigma_m, snr, min/max_range_m)."""
    for a, b in _chunks(ms):
        yield a, b, _targets(backend, ms[a:b])


def _chunks(ms: Sequence[Measurement]):
    """Runs of consecutive measurements the front end can take as one batch."""
    start = 0
    for k in range(1, len(ms) + 1):
        if k == len(ms) or k - start >= CHUNK or _key(ms[k]) != _key(ms[start]):
            yield start, k
            start = k


def _key(m: Measurement) -> tuple:
    raw = m.raw_if is not None and m.config is not None
    return (raw, id(m.config) if raw else None, len(m.profile), float(m.range_m[0]) if len(m.range_m) else 0.0)


def _targets(backend: CarvingBackend, ms: Sequence[Measurement]) -> dict[str, Any]:
    m0 = ms[0]
    if m0.raw_if is not None and m0.config is not None:
        return backend.targets_raw(np.stack([m.raw_if for m in ms]), m0.config)
    return backend.targets_profiles(np.asarray(m0.range_m), np.stack([m.profile for m in ms]), m0.config)


def _strongest(offsets: np.ndarray, snr: np.ndarray, k: int, min_rel: float) -> np.ndarray:
    """Mask of the k strongest echoes of each measurement, each within min_rel (power) of its strongest."""
    counts = np.diff(offsets)
    owner, peak = peak_per_measurement(offsets, snr)
    order = np.lexsort((-snr, owner))               # by measurement, strongest first
    rank = np.empty(snr.size, dtype=np.int64)
    rank[order] = np.arange(snr.size) - np.repeat(offsets[:-1], counts)
    return (rank < k) & (snr >= min_rel * peak[owner])


def detect(ms: Sequence[Measurement], carving_params: dict[str, Any] | None = None, arc_points: int = 5,
           max_range_m: float = 15.0, strongest: int = 2, min_rel_power: float = 0.1,
           backend: CarvingBackend | None = None) -> Detections:
    """Points of every measurement (robot frame): its `strongest` echoes within
    `min_rel_power` of its strongest (the rest are mostly multipath and
    side-lobe echoes that trace circles about the sensor as it sweeps), up to
    `max_range_m`. `backend`: the front end to reuse (else one made from `carving_params`)."""
    backend = backend or CarvingBackend(0.05, dict(carving_params or {}))
    counts = np.zeros(len(ms), dtype=np.int64)
    xy_parts: list[np.ndarray] = []
    w_parts: list[np.ndarray] = []
    e_parts: list[np.ndarray] = []
    frac = np.linspace(-0.5, 0.5, arc_points) if arc_points > 1 else np.zeros(1)
    beam_w = np.exp(-0.5 * (frac / 0.25) ** 2)
    for a, b, t in front_end_batches(ms, backend):
        offsets = np.asarray(t["offsets"], dtype=np.int64)
        rng = np.asarray(t["range_m"], dtype=np.float64)
        ew = echo_weights(offsets, np.asarray(t["snr"], dtype=np.float64), backend.prof["echo_weight"])
        owner = np.repeat(np.arange(b - a), np.diff(offsets))
        keep = (rng <= max_range_m) & _strongest(offsets, np.asarray(t["snr"], dtype=np.float64), strongest,
                                                 min_rel_power)
        owner, rng, ew = owner[keep], rng[keep], ew[keep]
        sub = ms[a:b]
        yaw = np.array([m.mount.yaw_rad + m.pan_rad for m in sub])[owner]
        width = np.array([m.beamwidth_rad for m in sub])[owner]
        mx = np.array([m.mount.x_m for m in sub])[owner]
        my = np.array([m.mount.y_m for m in sub])[owner]
        ang = yaw[:, None] + width[:, None] * frac[None, :]
        xy = np.stack([mx[:, None] + rng[:, None] * np.cos(ang), my[:, None] + rng[:, None] * np.sin(ang)], axis=-1)
        xy_parts.append(xy.reshape(-1, 2))
        w_parts.append((ew[:, None] * beam_w[None, :]).reshape(-1))
        e_parts.append(ew)
        counts[a:b] = np.bincount(owner, minlength=b - a) * len(frac)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    xy = np.concatenate(xy_parts) if xy_parts else np.zeros((0, 2))
    w = np.concatenate(w_parts) if w_parts else np.zeros(0)
    echo = np.concatenate(e_parts) if e_parts else np.zeros(0)
    return Detections(offsets, xy, w, len(frac), echo)
