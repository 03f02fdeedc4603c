"""SLAM for the IGEP Radar Lambda: submaps from odometry, correlative scan
matching against the map built so far, loop closures, a GTSAM pose graph.

One Lambda measurement is a single 26° beam; a stretch of driving (or one
sweep period) is enough to match. The measurements are cut into submaps
(`submap_m` driven, `submap_rad` turned or `submap_s` elapsed, whichever comes
first). A submap's points are placed in the frame of its first measurement
(its anchor) by the odometry — or, without odometry, by the motion model
(constant velocity: the last estimated motion continues). Each submap is then

1. registered (radarmap.slam.matcher) against the points of the previous
   `local_submaps` submaps at their current estimates, within ±`window_m`,
   ±`window_rad` of the odometry's prediction: a match constraint;
2. linked to its predecessor by the odometry (or motion model) constraint,
   σ growing with the distance and angle of the step;
3. checked for revisits: earlier submaps (outside the local window) whose
   estimate lies within `loop_radius_m` are matched with a wider window; a
   match that puts ≥ `loop_min_fit` of the points on the old map is added as a
   loop closure and the graph is re-optimised (Levenberg–Marquardt).

Match and loop constraints pass through a Cauchy kernel (radarmap.slam.graph).
A submap with fewer than `min_points` points (the radar saw nothing: open
space) gets no match; runs of such submaps are reported as gaps and bridged by
the odometry or the motion model. Each measurement's pose is its submap's
optimised anchor composed with its odometry (or motion-model) offset.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from radarmap.errors import InputError
from radarmap.measurement import Measurement
from radarmap.slam import poses as P
from radarmap.slam.arc_support import sharpen_arcs
from radarmap.slam.cross_check import PassCheck
from radarmap.slam.detections import Detections, append_detections, detect
from radarmap.slam.graph import Constraint, PoseGraph
from radarmap.slam.matcher import LikelihoodGrid, MatcherParams, MatchResult, grids, match
from radarmap.slam.odometry_calibration import CalibrationPrior, OdometryCalibration, recalibrate

# The settings run beside the defaults (docs/slam.md, step 11): each changes
# only which loop closures get in — the search's reach (radius, window,
# heading, how often), the fit a closure needs, the robust kernel — so every
# run sees the same submaps and the runs are draws of one estimator.
ALTERNATIVES: tuple[dict[str, Any], ...] = (
    {"loop_radius_m": 8.0, "loop_window_m": 5.0}, {"loop_radius_m": 6.0, "loop_window_m": 4.0},
    {"loop_radius_m": 2.5}, {"loop_heading_rad": math.radians(45)}, {"loop_every": 1}, {"loop_min_fit": 0.5},
    {"kernel_k": 2.0}, {"kernel_k": 4.0})
# Fields an alternative may not change: the choice itself.
_CHOICE_FIELDS = ("alternatives", "check_chunk_s", "check_tol_m", "check_min_chunks")


def _check_alternatives(alternatives: Any) -> None:
    if not isinstance(alternatives, (tuple, list)):
        raise InputError(f"alternatives: {alternatives!r} is invalid (expected a list of field: value maps)")
    names = [f for f in SlamParams.__dataclass_fields__ if f not in _CHOICE_FIELDS]
    for k, alt in enumerate(alternatives):
        if not isinstance(alt, dict):
            raise InputError(f"alternatives[{k}]: {alt!r} is invalid (expected a map of SlamParams fields to values)")
        for name in alt:
            if name not in names:
                raise InputError(f"alternatives[{k}]: field {name!r} is invalid (expected one of {', '.join(names)})")


@dataclass(frozen=True)
class SlamParams:
    submap_m: float = 2.0                 # driven distance per submap (m)
    submap_rad: float = math.radians(45)  # turned angle per submap (rad)
    submap_s: float = 6.0                 # time per submap (s): one sweep period of the simulator's default
    min_points: int = 40                  # points a submap needs to be matched (5 per detection)
    max_range_m: float = 10.0             # detections used up to this range (m)
    strongest: int = 2                    # echoes used per measurement: the strongest …
    min_rel_power: float = 0.1            # … within this power ratio of the measurement's strongest
    local_submaps: int = 8                # the map a submap is registered against: this many before it
    window_m: float = 0.5                 # sequential search window, ± (m)
    window_rad: float = math.radians(4)   # sequential search window, ± (rad)
    sequential: bool = False              # register each submap against the last ones too (see docs/slam.md)
    min_fit: float = 0.3                  # a sequential match needs this fraction of points on the map
    overlap_m: float = 0.3                # query arcs are matched only within this of the map's evidence (m)
    arc_support_keep: float = 0.0         # > 0: each arc keeps its points with this share of its best support by
                                          # the submap's other arcs (radarmap.slam.arc_support); 0: whole arcs
    arc_support_cell_m: float = 0.1       # … counted in cells this size (and their neighbours)
    loop_radius_m: float = 4.0            # revisit candidates: earlier anchors this close (m)
    loop_heading_rad: float = math.radians(30)  # … heading this close (rad): driven the other way a side-facing
                                          # sensor sees the other wall
    loop_min_gap: int = 15                # … and at least this many submaps back
    loop_window_m: float = 3.0            # loop search window, ± (m)
    loop_window_rad: float = math.radians(20)
    loop_edge_frac: float = 0.9           # a loop match this far out in its window (fraction, any axis) is refused:
                                          # the likelihood's peak may lie outside
    loop_min_fit: float = 0.55            # a loop closure needs this fraction of its points on the old map
    loop_query_submaps: int = 3           # submaps (this one and those before) matched as one loop query
    loop_every: int = 2                   # try loop closures every this many submaps
    loop_sigma_rad_min: float = math.radians(45)  # a loop constraint's heading σ is at least this (rad): docs/slam.md
    odo_sigma_m: float = 0.02             # odometry σ per step: a + b·distance (m)
    odo_sigma_frac: float = 0.02          # (m per m)
    odo_sigma_rad: float = math.radians(0.5)         # odometry heading σ: a + b·distance + c·|turn|
    odo_sigma_rad_per_m: float = math.radians(0.5)   # (rad per m)
    odo_sigma_rad_per_rad: float = 0.02              # (rad per rad)
    motion_sigma_m_per_s: float = 0.3     # motion-model σ without odometry: m per s of the step
    motion_sigma_rad_per_s: float = math.radians(10)
    motion_submap_s: float = 2.0          # time per submap without odometry (s)
    motion_window_m: float = 1.0          # sequential window without odometry (m)
    motion_window_rad: float = math.radians(8)
    kernel: str = "cauchy"
    kernel_k: float = 3.0
    calibrate_odometry: bool = False      # fit the odometry's systematic errors to the loop-corrected graph
                                          # (off: measured, docs/slam.md "Odometry self-calibration")
    calibration_min_loops: int = 3        # … once this many loop closures are in it
    calibration: CalibrationPrior = field(default_factory=CalibrationPrior)
    matcher: MatcherParams = field(default_factory=MatcherParams)
    passes: int = 1                       # offline: replay the submaps this many times in all, each pass looking
                                          # for loops from the previous pass's estimate (docs/slam.md "Passes";
                                          # measured: better on aces, worse on freiburg-101, so 1) …
    pass_tol_m: float = 0.05              # … until the anchors move less than this (RMS, m) between passes
    alternatives: tuple[dict[str, Any], ...] = ALTERNATIVES  # offline: runs with these fields changed as well;
                                          # the run whose passes agree best is kept (radarmap.slam.cross_check)
    check_chunk_s: float = 150.0          # … its trajectory cut into chunks this long (s) …
    check_tol_m: float = 0.45             # … a nearest echo agrees within this of the other passes' map (m) …
    check_min_chunks: int = 4             # … checked on drives of at least this many chunks (shorter: one run)

    def __post_init__(self) -> None:
        _check_alternatives(self.alternatives)
        for name in ("check_chunk_s", "check_tol_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and value > 0):
                raise InputError(f"{name}: {value!r} is invalid (expected a number > 0)")
        if isinstance(self.check_min_chunks, bool) or not isinstance(self.check_min_chunks, int) \
                or self.check_min_chunks < 3:
            raise InputError(f"check_min_chunks: {self.check_min_chunks!r} is invalid (expected a whole number ≥ 3: "
                             "a chunk is checked against the chunks beyond its neighbours)")
        if isinstance(self.passes, bool) or not isinstance(self.passes, int) or not 1 <= self.passes <= 100:
            raise InputError(f"passes: {self.passes!r} is invalid (expected a whole number 1 … 100)")
        if not (isinstance(self.pass_tol_m, (int, float)) and self.pass_tol_m >= 0):
            raise InputError(f"pass_tol_m: {self.pass_tol_m!r} is invalid (expected a distance ≥ 0 in m)")
        for k, alt in enumerate(self.alternatives):  # each alternative's own values checked now, not at its run
            try:
                replace(self, **alt, alternatives=())
            except InputError as e:
                raise InputError(f"alternatives[{k}]: {e}") from None


@dataclass
class SlamResult:
    t_s: np.ndarray                    # (n,) measurement times
    poses: np.ndarray                  # (n, 3) estimated robot poses x_m, y_m, theta_rad
    anchors: np.ndarray                # (m, 3) optimised submap anchors
    anchor_index: np.ndarray           # (m,) measurement index of each anchor
    odometry: bool                     # True: odometry was used; False: radar alone on the motion model
    gaps: list[dict[str, Any]]         # runs of submaps without enough detections
    matches: int = 0
    loops_accepted: int = 0
    loops_rejected: int = 0            # accepted by the matcher, weighed down by the kernel (> 3 σ after LM)
    loop_attempts: int = 0
    loops_at_window_edge: int = 0      # loop matches refused: their peak at the search window's edge
    params: dict[str, Any] = field(default_factory=dict)
    odometry_calibration: dict[str, float] = field(default_factory=dict)  # the fitted systematic errors
    links: list[str] = field(default_factory=list)  # per submap: how it is tied to the one before (start | match |
                                                    # odometry | motion)
    pass_moves_m: list[float] = field(default_factory=list)  # per pass after the first: the anchors' RMS move (m)
    cross_check: list[dict[str, Any]] = field(default_factory=list)  # per run: its changed fields, agreement, chosen

    def rows(self) -> np.ndarray:
        """(n, 4) t, x, y, θ for trajectory.csv."""
        return np.column_stack([self.t_s, self.poses])

    def summary(self) -> dict[str, Any]:
        return {"submaps": int(len(self.anchors)), "odometry": self.odometry, "matches": self.matches,
                "loop_attempts": self.loop_attempts, "loops_at_window_edge": self.loops_at_window_edge,
                "loops_accepted": self.loops_accepted,
                "loops_rejected_by_kernel": self.loops_rejected, "odometry_calibration": self.odometry_calibration,
                "passes": 1 + len(self.pass_moves_m), "pass_moves_m": [round(v, 4) for v in self.pass_moves_m],
                "gaps": self.gaps, "cross_check": self.cross_check}


class SubmapCutter:
    """Where submaps end, one measurement at a time: a submap closes before the
    measurement that completes `submap_m` driven, `submap_rad` turned or its
    time span since the submap's first measurement, whichever comes first."""

    def __init__(self, p: SlamParams, odometry: bool) -> None:
        self.p = p
        self.span_s = p.submap_s if odometry else p.motion_submap_s
        self.dist_m = self.turn_rad = 0.0

    def closes(self, step_m: float, step_rad: float, dt_since_start_s: float) -> bool:
        self.dist_m += step_m
        self.turn_rad += step_rad
        if self.dist_m >= self.p.submap_m or self.turn_rad >= self.p.submap_rad or dt_since_start_s >= self.span_s:
            self.dist_m = self.turn_rad = 0.0
            return True
        return False


def _segments(t: np.ndarray, odo: np.ndarray | None, p: SlamParams) -> list[tuple[int, int]]:
    """Submaps as [start, end) measurement ranges."""
    out, start = [], 0
    cutter = SubmapCutter(p, odo is not None)
    if odo is not None and len(t) > 1:
        d = P.between(odo[:-1], odo[1:])
        step_m, step_rad = np.hypot(d[:, 0], d[:, 1]), np.abs(d[:, 2])
    else:
        step_m = step_rad = np.zeros(max(len(t) - 1, 0))
    for k in range(1, len(t)):
        if cutter.closes(float(step_m[k - 1]), float(step_rad[k - 1]), float(t[k] - t[start])):
            out.append((start, k))
            start = k
    out.append((start, len(t)))
    return out


def _check(ms: Sequence[Measurement], odometry: np.ndarray | None) -> np.ndarray:
    if len(ms) == 0:
        raise InputError("measurements: 0 is invalid (expected at least one radar measurement)")
    t = np.array([m.t_s for m in ms], dtype=np.float64)
    bad = np.flatnonzero(np.diff(t) < 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(f"t_s: {t[i]} at measurement {i} is invalid (expected >= {t[i - 1]}, time order)")
    if odometry is not None and np.shape(odometry) != (len(ms), 3):
        raise InputError(f"odometry: shape {np.shape(odometry)} is invalid (expected ({len(ms)}, 3))")
    return t


# A reference cell "has evidence" above this share of the likelihood field's saturation.
OVERLAP_LEVEL = 0.2


class _Slam:
    """The incremental state: submaps, graph, velocity of the motion model."""

    def __init__(self, t: np.ndarray, odo: np.ndarray | None, det: Detections, p: SlamParams,
                 prior: np.ndarray | None = None) -> None:
        self.t, self.odo, self.det, self.p = t, odo, det, p
        # A later pass: the previous pass's anchors (m, 3), where loops are looked for and matched.
        self.prior = prior
        self.graph = PoseGraph(kernel=p.kernel, kernel_k=p.kernel_k)
        self.segs: list[tuple[int, int]] = []
        self.local_rel: list[np.ndarray] = []   # per submap: (n_k, 3) measurement poses in the anchor frame
        self.points: list[tuple[np.ndarray, np.ndarray]] = []  # per submap: anchor-frame points, weights
        self.twist = np.zeros(3)                 # motion model: (vx, vy, ω) in the robot frame, per s
        self.loop_constraints: list[Constraint] = []
        self.matches = self.loop_attempts = self.loops_at_window_edge = 0
        self.sparse: list[int] = []
        self.links: list[str] = ["start"]
        self.twists: list[np.ndarray] = []    # per submap: the motion model's twist its offsets were made with
        self.reoptimized = 0                  # loop closures that re-optimised the graph (earlier estimates moved)
        self.calibration = OdometryCalibration()
        self.odo_links: list[tuple[int, np.ndarray, Constraint]] = []  # node, raw odometry step, its constraint

    def extend(self, t: np.ndarray, odo: np.ndarray | None, det: Detections) -> None:
        """Append measurements (online use): their times, odometry poses and detections."""
        self.t = np.concatenate([self.t, t])
        if self.odo is not None:
            self.odo = np.concatenate([self.odo, np.asarray(odo, dtype=np.float64).reshape(-1, 3)])
        self.det = append_detections(self.det, det)

    # -- one submap ------------------------------------------------------------
    def _relative(self, a: int, b: int) -> np.ndarray:
        if self.odo is not None:
            return P.between(self.odo[a], self.odo[a:b])
        dt = (self.t[a:b] - self.t[a])[:, None]
        return self._exp(self.twist[None, :] * dt)

    @staticmethod
    def _exp(xi: np.ndarray) -> np.ndarray:
        """Pose2 exponential of twists (n, 3)·dt: constant-velocity arcs."""
        vx, vy, w = xi[:, 0], xi[:, 1], xi[:, 2]
        small = np.abs(w) < 1e-9
        ws = np.where(small, 1.0, w)
        s, c = np.sin(w), np.cos(w)
        a = np.where(small, 1.0, s / ws)
        b = np.where(small, 0.0, (1 - c) / ws)
        return np.stack([a * vx - b * vy, b * vx + a * vy, P.wrap(w)], axis=1)

    def _submap_points(self, a: int, b: int, rel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The submap's arc points in its anchor frame, their weights, and one echo weight per arc."""
        o = self.det.offsets
        lo, hi = o[a], o[b]
        if hi <= lo:
            return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
        owner = np.repeat(np.arange(b - a), np.diff(o[a:b + 1]))
        r = rel[owner]
        pts = self.det.xy_m[lo:hi]
        c, s = np.cos(r[:, 2]), np.sin(r[:, 2])
        xy = np.stack([r[:, 0] + c * pts[:, 0] - s * pts[:, 1], r[:, 1] + s * pts[:, 0] + c * pts[:, 1]], axis=1)
        arc = self.det.arc
        echo = self.det.echo_w[lo // arc:hi // arc] if self.det.echo_w is not None else self.det.w[lo:hi]
        pw = self.det.w[lo:hi]
        if self.p.arc_support_keep > 0:
            xy, pw = sharpen_arcs(xy, pw, owner, arc, self.p.arc_support_cell_m, self.p.arc_support_keep)
        return xy, pw, echo

    def _placed(self, j: int) -> np.ndarray:
        """Where loop search places submap j: the previous pass's estimate in a later pass, else the graph's."""
        return self.prior[j] if self.prior is not None else np.asarray(self.graph.estimate[j])

    def _world_points(self, ids: Sequence[int], placed: bool = False) -> tuple[np.ndarray, np.ndarray]:
        xs, ws = [], []
        for j in ids:
            pts, w, _ = self.points[j]
            if len(pts):
                xs.append(P.transform_points(self._placed(j) if placed else np.asarray(self.graph.estimate[j]), pts))
                ws.append(w)
        if not xs:
            return np.zeros((0, 2)), np.zeros(0)
        return np.concatenate(xs), np.concatenate(ws)

    def _match(self, ref_ids: Sequence[int], pts: np.ndarray, w: np.ndarray, guess, win_m: float,
               win_rad: float, prior_cov: np.ndarray | None = None, placed: bool = False) -> MatchResult | None:
        if len(pts) < self.p.min_points:
            return None
        ref, rw = self._world_points(ref_ids, placed)
        # Only the reference near where the query can land.
        q = P.transform_points(np.asarray(guess), pts)
        reach = win_m + 1.0 + win_rad * float(np.max(np.hypot(pts[:, 0], pts[:, 1])))
        lo, hi = q.min(axis=0) - reach, q.max(axis=0) + reach
        near = np.all((ref >= lo) & (ref <= hi), axis=1)
        ref, rw = ref[near], rw[near]
        if len(ref) < self.p.min_points:
            return None
        mp = self.p.matcher
        margin = win_m + 1.0
        fine, coarse = grids(ref, rw, mp, margin)
        pts, w = self._overlap(fine, pts, w, guess)
        if len(pts) < self.p.min_points:
            return None
        return match(fine, coarse, pts, w, tuple(guess), win_m, win_rad, mp, prior_cov, group=self.det.arc)

    def _overlap(self, fine: LikelihoodGrid, pts: np.ndarray, w: np.ndarray, guess) -> tuple[np.ndarray, np.ndarray]:
        """Only the query's arcs that land, at the guess, where the reference has
        evidence within `overlap_m`: the rest (walls the map has not seen yet)
        would pull the match toward the map's edge — a bias along a corridor."""
        arc = self.det.arc
        q = P.transform_points(np.asarray(guess), pts)
        cells = max(1, int(round(self.p.overlap_m / fine.cell_m)))
        from scipy.ndimage import maximum_filter

        near = maximum_filter(fine.field.reshape(fine.shape) > OVERLAP_LEVEL, size=2 * cells + 1).ravel()
        idx = fine.index(q)
        inside = np.where(idx >= 0, near[np.maximum(idx, 0)], False).reshape(-1, arc).any(axis=1)
        return pts.reshape(-1, arc, 2)[inside].reshape(-1, 2), w[inside]

    def _odo_cov(self, delta: np.ndarray, dt: float) -> np.ndarray:
        p = self.p
        if self.odo is None:
            s_m = 0.02 + p.motion_sigma_m_per_s * dt
            s_r = math.radians(0.5) + p.motion_sigma_rad_per_s * dt
        else:
            d = math.hypot(delta[0], delta[1])
            s_m = p.odo_sigma_m + p.odo_sigma_frac * d
            s_r = p.odo_sigma_rad + p.odo_sigma_rad_per_m * d + p.odo_sigma_rad_per_rad * abs(delta[2])
        return np.diag([s_m ** 2, s_m ** 2, s_r ** 2])

    def add_submap(self, a: int, b: int) -> None:
        i = len(self.segs)
        rel = self._relative(a, b)
        self.twists.append(self.twist.copy())
        self.segs.append((a, b))
        self.local_rel.append(rel)
        pts, pw, w = self._submap_points(a, b, self._offsets(i))
        self.points.append((pts, pw, w))
        if i == 0:
            self.graph.add_node(0, self.odo[a] if self.odo is not None else (0.0, 0.0, 0.0))
            return
        self._sequential(i, a, pts, w)
        if len(pts) < self.p.min_points:
            self.sparse.append(i)
        if i % self.p.loop_every == 0:
            self._loops(i)

    def _sequential(self, i: int, a: int, pts: np.ndarray, w: np.ndarray) -> None:
        """Submap i against the last `local_submaps`: the posterior of its pose given
        the odometry (or motion model) prediction as prior and the scan likelihood —
        one constraint from i−1, the prediction's alone when the match fails."""
        p = self.p
        pa = self.segs[i - 1][0]
        prev = np.asarray(self.graph.estimate[i - 1])
        dt = float(self.t[a] - self.t[pa])
        raw = None
        if self.odo is not None:
            raw = P.between(self.odo[pa], self.odo[a])
            delta = self.calibration.apply(raw)
            win_m, win_rad = p.window_m, p.window_rad
        else:
            delta = self._exp((self.twist * dt)[None, :])[0]
            win_m, win_rad = p.motion_window_m, p.motion_window_rad
        guess = P.compose(prev, delta)
        odo_cov = self._odo_cov(delta, dt)
        self.graph.add_node(i, guess)
        ids = list(range(max(0, i - p.local_submaps), i))
        # The prior in the world frame: the step's covariance (frame of i) rotated back.
        prior = P.rotate_cov_xy(odo_cov, -guess[2])
        use = p.sequential or self.odo is None
        r = self._match(ids, pts, w, guess, win_m, win_rad, prior) if use else None
        if r is None or r.fit < p.min_fit:
            kind = "odometry" if self.odo is not None else "motion"
            c = Constraint(i - 1, i, tuple(delta), odo_cov, kind, robust=False)
            self.graph.add(c)
            if raw is not None:
                self.odo_links.append((i, raw, c))
            self.links.append(kind)
            return
        self.links.append("match")
        self.matches += 1
        x = np.asarray(r.pose)
        self.graph.add_node(i, x)
        m = P.between(prev, x)
        self.graph.add(Constraint(i - 1, i, tuple(m), P.rotate_cov_xy(r.cov, x[2]), "match", robust=False))
        if self.odo is None and dt > 0:
            self.twist = np.array([m[0], m[1], m[2]]) / dt

    def _loops(self, i: int) -> None:
        p = self.p
        here = self._placed(i)
        old = np.array([self._placed(j) for j in range(i - p.loop_min_gap + 1)]) if i >= p.loop_min_gap \
            else np.zeros((0, 3))
        if len(old) == 0:
            return
        j = loop_candidate(old, here, p.loop_radius_m, p.loop_heading_rad)
        if j is None:
            return
        q_ids = list(range(max(0, i - p.loop_query_submaps + 1), i + 1))
        xs, ws = [], []
        for k in q_ids:  # the query: recent submaps placed in the frame of submap i
            pts, _, w = self.points[k]
            if len(pts):
                rel = P.between(here, self._placed(k))
                xs.append(P.transform_points(rel, pts))
                ws.append(w)
        if not xs:
            return
        pts, w = np.concatenate(xs), np.concatenate(ws)
        ref_ids = [k for k in range(j - 2, j + 3) if 0 <= k < i - p.loop_min_gap + 1]
        self.loop_attempts += 1
        r = self._match(ref_ids, pts, w, here, p.loop_window_m, p.loop_window_rad, placed=True)
        if r is None or r.fit < p.loop_min_fit:
            return
        x = np.asarray(r.pose)
        if not inside_window(x, here, p.loop_edge_frac * p.loop_window_m, p.loop_edge_frac * p.loop_window_rad):
            self.loops_at_window_edge += 1
            return
        cov = np.array(r.cov, dtype=np.float64)
        cov[2, 2] = max(cov[2, 2], p.loop_sigma_rad_min ** 2)
        c = Constraint(j, i, tuple(P.between(self._placed(j), x)),
                       P.rotate_cov_xy(cov, x[2]), "loop", robust=True)
        self.graph.add(c)
        self.loop_constraints.append(c)
        self.graph.optimize()
        self.reoptimized += 1
        self._recalibrate()

    def _recalibrate(self) -> None:
        """The odometry's systematic errors refitted to the loop-corrected graph, every
        odometry constraint corrected with them, and the graph re-optimised."""
        p = self.p
        if not p.calibrate_odometry or len(self.loop_constraints) < p.calibration_min_loops:
            return
        self.use_calibration(recalibrate(self.graph, self.odo_links, self.loop_constraints, self.calibration,
                                         p.calibration))
        self.graph.optimize()

    def use_calibration(self, calibration: OdometryCalibration) -> None:
        """Correct the odometry by `calibration` from now on, and draw every
        submap's points again from the corrected odometry (as the trajectory
        is), so that later matches see the calibrated shapes."""
        self.calibration = calibration
        self.points = [self._submap_points(a, b, self._offsets(j)) for j, (a, b) in enumerate(self.segs)]

    # -- results -----------------------------------------------------------------
    def gaps(self) -> list[dict[str, Any]]:
        runs: list[list[int]] = []
        for i in self.sparse:
            if runs and runs[-1][-1] == i - 1:
                runs[-1].append(i)
            else:
                runs.append([i])
        out = []
        for r in runs:
            a, b = self.segs[r[0]][0], self.segs[r[-1]][1] - 1
            out.append({"t_start_s": float(self.t[a]), "t_end_s": float(self.t[b]), "submaps": len(r),
                        "measurements": int(b - a + 1)})
        return out

    def _offsets(self, i: int) -> np.ndarray:
        """Submap i's measurement poses in its anchor frame, the odometry's corrected by the calibration."""
        rel = self.local_rel[i]
        return self.calibration.apply(rel) if self.odo is not None else rel

    def trajectory(self) -> np.ndarray:
        """Each measurement at its anchor ∘ its offset, plus a growing share of
        the correction the graph made at the next anchor (the difference between
        where the prediction put it and where it is): continuous across submaps."""
        out = np.zeros((len(self.t), 3))
        n = len(self.segs)
        for i, (a, b) in enumerate(self.segs):
            x = np.asarray(self.graph.estimate[i])
            poses = P.compose(x, self._offsets(i))
            if i + 1 < n:
                nxt = self.segs[i + 1][0]
                # Where this submap's own offsets put the next anchor.
                step = (self.calibration.apply(P.between(self.odo[a], self.odo[nxt])) if self.odo is not None
                        else self._exp((self.twists[i] * (self.t[nxt] - self.t[a]))[None, :])[0])
                pred = P.compose(x, step)
                d = P.between(pred, np.asarray(self.graph.estimate[i + 1]))
                f = (self.t[a:b] - self.t[a]) / max(self.t[self.segs[i + 1][0]] - self.t[a], 1e-9)
                # The correction, expressed in the frame of the predicted anchor, shared linearly.
                corr = P.compose(pred, f[:, None] * d[None, :])
                shift = corr - pred[None, :]
                poses = poses + np.column_stack([shift[:, 0], shift[:, 1], f * d[2]])
                poses[:, 2] = P.wrap(poses[:, 2])
            out[a:b] = poses
        return out


def loop_candidate(old: np.ndarray, here: np.ndarray, radius_m: float, heading_rad: float) -> int | None:
    """Index of the earlier anchor (rows of `old`: x_m, y_m, θ_rad) nearest to
    `here` within `radius_m` whose heading is within `heading_rad` of its
    heading; None if there is none. A directional sensor driven back the other
    way looks at other surfaces: a match between the two finds no true peak."""
    d = np.hypot(old[:, 0] - here[0], old[:, 1] - here[1])
    turn = np.abs(P.wrap(old[:, 2] - here[2]))
    cand = np.flatnonzero((d < radius_m) & (turn <= heading_rad))
    return int(cand[np.argmin(d[cand])]) if cand.size else None


def inside_window(pose: np.ndarray, guess: np.ndarray, half_m: float, half_rad: float) -> bool:
    """Is `pose` within ±half_m of `guess` in x and y and ±half_rad in θ? A
    match at its window's edge has its peak there because the true one lies
    outside (or there is none): refused, not added."""
    return bool(abs(pose[0] - guess[0]) <= half_m and abs(pose[1] - guess[1]) <= half_m
                and abs(P.wrap(pose[2] - guess[2])) <= half_rad)


def run_slam(ms: Sequence[Measurement], odometry: np.ndarray | None = None, params: SlamParams | None = None,
             carving_params: dict[str, Any] | None = None, detections: Detections | None = None) -> SlamResult:
    """The trajectory of `ms` from their radar data and, when given, the
    odometry poses (n, 3) at each measurement (their `robot` poses are not read).
    On a drive of at least `check_min_chunks` chunks the SLAM runs with each of
    `alternatives` too and keeps the run whose passes agree best
    (radarmap.slam.cross_check; every run's agreement is in `cross_check`).
    radarmap.slam.online does one run, one measurement at a time."""
    p = params or SlamParams()
    t = _check(ms, odometry)
    odo = None if odometry is None else np.asarray(odometry, dtype=np.float64)
    runs = [p] + [replace(p, **alt, alternatives=()) for alt in p.alternatives]
    if len(runs) == 1 or detections is not None or len(t) == 0 or (t[-1] - t[0]) // p.check_chunk_s + 1 < \
            p.check_min_chunks:
        return _run_once(ms, t, odo, p, carving_params, detections)
    return _chosen(ms, t, odo, runs, carving_params)


def kept_run(cross_check: list[dict[str, Any]]) -> str:
    """The run a choice kept, as its changes ('loop_radius_m 8, loop_window_m 5'; 'the defaults')."""
    kept = next(c for c in cross_check if c["chosen"])
    return ", ".join(f"{k} {v:g}" for k, v in kept["changed"].items()) or "the defaults"


def _run_once(ms: Sequence[Measurement], t: np.ndarray, odo: np.ndarray | None, p: SlamParams,
              carving_params: dict[str, Any] | None, detections: Detections | None) -> SlamResult:
    det = detections if detections is not None else detect(ms, carving_params, max_range_m=p.max_range_m,
                                                          strongest=p.strongest, min_rel_power=p.min_rel_power)
    s = _Slam(t, odo, det, p)
    for a, b in _segments(t, odo, p):
        s.add_submap(a, b)
    return finish(s)


def _chosen(ms: Sequence[Measurement], t: np.ndarray, odo: np.ndarray | None, runs: list[SlamParams],
            carving_params: dict[str, Any] | None) -> SlamResult:
    """Every run of `runs` (the first is the default), the one whose passes agree best."""
    check = PassCheck(ms, carving_params)
    first = runs[0]
    front_ends: dict[tuple, Detections] = {}  # the runs that detect alike share one front end
    results: list[SlamResult] = []
    checks: list[dict[str, Any]] = []
    for k, p in enumerate(runs):
        key = (p.max_range_m, p.strongest, p.min_rel_power)
        if key not in front_ends:
            front_ends[key] = detect(ms, carving_params, max_range_m=p.max_range_m, strongest=p.strongest,
                                     min_rel_power=p.min_rel_power)
        results.append(_run_once(ms, t, odo, p, carving_params, front_ends[key]))
        agreement = check.agreement(results[-1].poses, first.check_chunk_s, first.check_tol_m, first.max_range_m)
        checks.append({"changed": dict(first.alternatives[k - 1]) if k else {}, **agreement.as_dict()})
    chosen = int(np.argmax([c["agreement"] for c in checks]))  # the first of equals: the default before the rest
    for k, c in enumerate(checks):
        c["chosen"] = k == chosen
    best = results[chosen]
    best.cross_check = checks
    best.params = _plain_params(first)
    best.params["chosen"] = checks[chosen]["changed"]
    return best


def finish(s: _Slam) -> SlamResult:
    """The final optimisation and the result of the submaps added so far —
    after the later passes (`passes`): the same submaps replayed, each pass
    looking for loops from the previous pass's estimate, until the anchors
    move less than `pass_tol_m`."""
    s.graph.optimize()
    moves: list[float] = []
    for _ in range(s.p.passes - 1):
        if not s.loop_constraints:
            break  # no loop found: a replay would find none either
        before = _anchors(s)
        s = _replay(s, before)
        moves.append(float(np.sqrt(np.mean(np.sum((_anchors(s)[:, :2] - before[:, :2]) ** 2, axis=1)))))
        if moves[-1] < s.p.pass_tol_m:
            break
    result = _result(s)
    result.pass_moves_m = moves
    return result


def _anchors(s: _Slam) -> np.ndarray:
    return np.array([s.graph.estimate[i] for i in range(len(s.segs))]).reshape(-1, 3)


def _replay(prev: _Slam, prior: np.ndarray) -> _Slam:
    """The submaps of `prev` again, their loops looked for and matched where `prior` places them."""
    s = _Slam(prev.t, prev.odo, prev.det, prev.p, prior=prior)
    for a, b in prev.segs:
        s.add_submap(a, b)
    s.graph.optimize()
    return s


def _result(s: _Slam) -> SlamResult:
    rejected = sum(1 for c in s.loop_constraints if s.graph.whitened_error(c) > 3.0)
    anchors = _anchors(s)
    return SlamResult(s.t, s.trajectory(), anchors, np.array([a for a, _ in s.segs], dtype=np.int64),
                      s.odo is not None, s.gaps(), matches=s.matches, loops_accepted=len(s.loop_constraints) - rejected,
                      loops_rejected=rejected, loop_attempts=s.loop_attempts, loops_at_window_edge=s.loops_at_window_edge,
                      params=_plain_params(s.p), odometry_calibration=s.calibration.summary(), links=s.links)


def _plain_params(p: SlamParams) -> dict[str, Any]:
    d = asdict(p)
    d["matcher"] = dict(d["matcher"])
    d["alternatives"] = [dict(a) for a in d["alternatives"]]
    return d
