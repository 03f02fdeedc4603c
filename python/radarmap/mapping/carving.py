"""`arc-carving`: targets, not bins; arcs carved by the free space of other views.

Per measurement the front end (Rust, `radarmap_core::dsp::targets`) turns the
raw IF into detections — comb-free per-ramp spectra, OS-CFAR at `pfa`, a
sub-bin range and a range σ from the SNR and the sweep bandwidth — or, for a
source without raw IF, runs the same CFAR on its profile. The evidence grid
(Rust, `radarmap_grid::carving`) adds, per orientation of the line of sight,
reflector evidence on each detection's arc and free-space evidence in front of
it. `interpret_evidence` turns that into p(O): a cell is occupied when the
views that could have seen a wall there (the same orientations) mostly did.
docs/mapper.md explains every parameter.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from radarmap import _core
from radarmap._core import CarvingMapper, detect_targets_profiles, detect_targets_raw
from radarmap.errors import InputError
from radarmap.mapping.traversed import SensorPath, traversed_mask

# Front end: OS-CFAR at Pfa per independent range cell; Hann-windowed ramps
# zero-padded 4×; guard = Hann's ±2-bin main lobe; 8 training cells a side.
FRONT_END_DEFAULTS: dict[str, Any] = {
    "pfa": 1e-4, "padding": 4, "guard_bins": 2, "training_bins": 8, "rank_fraction": 0.75,
}
# Reading the evidence: a Beta(prior, prior) prior on "this orientation reflects";
# free space is claimed as far as the free views cover the orientations
# (`full_free_bins` of the 8 orientation bins = 90° for a fully free cell).
INTERPRET_DEFAULTS: dict[str, Any] = {"prior": 1.0, "full_free_bins": 4, "p_free_floor": 0.05,
                                      "lam": 0.3, "lam_other": 0.08, "thin": True}
# Cells within this of the sensor's path are free: the robot was there
# (radarmap.mapping.traversed; 0 = off).
TRAVERSED_DEFAULTS: dict[str, Any] = {"traversed_radius_m": 0.2}
# Profiles that come without raw IF (a server's block profile, a ROS bag's, a
# Navtech azimuth): their noise model; each echo's weight relative to the
# strongest of its measurement, and two options, off by default: the floor
# below which an echo is dropped (−18 dB maps the report's cases better but
# breaks forward-facing drives down corridors: a dropped grazing side-wall echo
# lets a far corner's wide arc through) and range attenuation, an echo at r
# weighing 1 / (1 + (r / `range_falloff_m`)²) (better in large rooms, worse
# outdoors); measured in docs/mapper.md "Weak echoes dropped", "Range attenuation".
ECHO_WEIGHTS = ("power", "amplitude", "flat")
# The Lambda's −3 dB beamwidth (thesis 6.1.1): the reading's miss kernel before any look has come.
LAMBDA_BEAMWIDTH_RAD = math.radians(26.0)
PROFILE_DEFAULTS: dict[str, Any] = {"profile_noise": "amplitude", "profile_db_per_unit": 1.0,
                                    "echo_weight": "power", "echo_floor_db": -200.0, "range_falloff_m": 0.0}


def default_params() -> dict[str, Any]:
    return {**FRONT_END_DEFAULTS, **dict(CarvingMapper.default_params()), **INTERPRET_DEFAULTS, **PROFILE_DEFAULTS,
            **TRAVERSED_DEFAULTS}


def _split(params: dict[str, Any]) -> tuple[dict, dict, dict, dict]:
    """(front end, grid, interpretation, profile/echo) parameters, defaults filled in."""
    grid_keys = set(CarvingMapper.param_names())
    fe = {k: params.get(k, v) for k, v in FRONT_END_DEFAULTS.items()}
    grid = {k: v for k, v in params.items() if k in grid_keys}
    interp = {k: params.get(k, v) for k, v in INTERPRET_DEFAULTS.items()}
    prof = {k: params.get(k, v) for k, v in {**PROFILE_DEFAULTS, **TRAVERSED_DEFAULTS}.items()}
    return fe, grid, interp, prof


def _check_front_end(fe: dict[str, Any]) -> None:
    checks = {
        "pfa": (lambda v: 0 < v < 0.5, "a probability in (0, 0.5)"),
        "padding": (lambda v: float(v).is_integer() and 1 <= v <= 64, "an integer 1 … 64"),
        "guard_bins": (lambda v: float(v).is_integer() and 0 <= v <= 16, "an integer 0 … 16"),
        "training_bins": (lambda v: float(v).is_integer() and 1 <= v <= 64, "an integer 1 … 64"),
        "rank_fraction": (lambda v: 0 < v <= 1, "a fraction in (0, 1]"),
    }
    for k, (ok, what) in checks.items():
        v = fe[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
            raise InputError(f"{k}: {v!r} is invalid (expected {what})")


def _check_interpret(p: dict[str, Any], prof: dict[str, Any]) -> None:
    def num(k, lo, hi):
        v = p[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo <= v <= hi):
            raise InputError(f"{k}: {v!r} is invalid (expected a number {lo} … {hi})")
    num("prior", 0.01, 100)
    num("full_free_bins", 1, 8)
    num("p_free_floor", 0.0, 0.5)
    if prof["echo_weight"] not in ECHO_WEIGHTS:
        raise InputError(f"echo_weight: {prof['echo_weight']!r} is invalid (expected one of {', '.join(ECHO_WEIGHTS)})")
    if not isinstance(p["thin"], bool):
        raise InputError(f"thin: {p['thin']!r} is invalid (expected true or false)")
    floor = prof["echo_floor_db"]
    if isinstance(floor, bool) or not isinstance(floor, (int, float)) or not -200.0 <= floor <= 0.0:
        raise InputError(f"echo_floor_db: {floor!r} is invalid (expected a number of dB −200 … 0; −200 keeps every echo)")
    falloff = prof["range_falloff_m"]
    if isinstance(falloff, bool) or not isinstance(falloff, (int, float)) or not 0.0 <= falloff <= 10000.0:
        raise InputError(f"range_falloff_m: {falloff!r} is invalid (expected a distance 0 … 10000 m; 0 = off)")
    radius = prof["traversed_radius_m"]
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not 0.0 <= radius <= 5.0:
        raise InputError(f"traversed_radius_m: {radius!r} is invalid (expected a distance 0 … 5 m; 0 = off)")
    if prof["profile_noise"] not in ("amplitude", "log-power"):
        raise InputError(f"profile_noise: {prof['profile_noise']!r} is invalid (expected one of amplitude, log-power)")


# Evidence (views) that makes a cell known: the reading's own constant
# (radarmap_grid::carving::read), where its other constants live.
KNOWN_MIN_EVIDENCE = _core.CARVING_KNOWN_MIN_EVIDENCE


def interpret_evidence(hit: np.ndarray, free: np.ndarray, *, prior: float = 1.0, full_free_bins: float = 4,
                       p_free_floor: float = 0.05, lam: float = 1.0, lam_other: float = 0.0,
                       thin: bool = True, miss_halfwidth_rad: float = LAMBDA_BEAMWIDTH_RAD) -> dict[str, np.ndarray]:
    """Evidence (rows, cols, bins) → layers. Per cell the orientation with the
    most reflector evidence (a bin and its two neighbours: ±34°) is weighed
    against the free evidence of the views that should have seen a reflector
    of that orientation (their share falls off linearly to 0 at
    `miss_halfwidth_rad`, the beamwidth, from its axis; the rest count at
    `lam_other`): p = (H + a) / (H + λ·F_facing + λ_other·F_rest + 2a). A cell
    without reflector evidence is free as far as its free views cover the
    orientations. A cell with reflector evidence of a tenth of a view (one
    view behind a mapped reflector) or more is at most doubtful (p ≥ 0.3);
    with `thin`, only the ridge of a band stays occupied. Read in Rust
    (radarmap_grid::carving::read, docs/mapper.md "Reading the evidence");
    the layers are float32 / bool, (rows, cols)."""
    hit32, free32 = (np.ascontiguousarray(x, dtype=np.float32) for x in (hit, free))
    return dict(_core.read_carving_evidence(hit32, free32, prior=float(prior), full_free_bins=float(full_free_bins),
                                            p_free_floor=float(p_free_floor), lam=float(lam),
                                            lam_other=float(lam_other), thin=bool(thin),
                                            miss_halfwidth_rad=float(miss_halfwidth_rad)))


def strong_echoes(targets: dict[str, Any], floor_db: float) -> dict[str, Any]:
    """The targets without the echoes more than `floor_db` below the strongest of
    their measurement (power): they neither add reflector evidence nor end the
    free space in front of the echoes behind them."""
    if floor_db <= -200.0:  # off (the default): nothing to compute on the mapping's hot path
        return targets
    offsets = np.asarray(targets["offsets"], dtype=np.int64)
    snr = np.asarray(targets["snr"], dtype=np.float64)
    if snr.size == 0:
        return targets
    owner, peak = peak_per_measurement(offsets, snr)
    keep = snr >= peak[owner] * 10.0 ** (floor_db / 10.0)
    if keep.all():
        return targets
    out = {k: (np.asarray(v)[keep] if np.ndim(v) == 1 and k != "offsets" else v) for k, v in targets.items()}
    out["offsets"] = np.concatenate([[0], np.cumsum(np.bincount(owner[keep], minlength=peak.size))])
    return out


def peak_per_measurement(offsets: np.ndarray, snr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the measurement of each echo, the strongest SNR of each measurement; 0 without echoes)."""
    counts = np.diff(offsets)
    owner = np.repeat(np.arange(counts.size), counts)
    peak = np.zeros(counts.size)
    np.maximum.at(peak, owner, snr)
    return owner, peak


def echo_weights(offsets: np.ndarray, snr: np.ndarray, mode: str) -> np.ndarray:
    """Reflector weight per echo: 1 for the strongest of its measurement, else
    its amplitude relative to the strongest (`amplitude`), or 1 (`flat`)."""
    w = np.ones(snr.shape, dtype=np.float64)
    if mode == "flat" or snr.size == 0:
        return w
    owner, peak = peak_per_measurement(offsets, snr)
    w = np.sqrt(snr / peak[owner])
    if mode == "amplitude":
        return w
    if mode == "power":
        return w * w
    raise InputError(f"echo_weight: {mode!r} is invalid (expected one of amplitude, power, flat)")


def range_weights(range_m: np.ndarray, falloff_m: float) -> np.ndarray:
    """Per echo, 1 / (1 + (r / falloff_m)²): half weight at the falloff range; 1 when off (0)."""
    if falloff_m <= 0:
        return np.ones(np.shape(range_m))
    return 1.0 / (1.0 + (np.asarray(range_m, dtype=np.float64) / falloff_m) ** 2)


class CarvingBackend:
    """Front end + evidence grid; the Mapper's backend for `arc-carving`."""

    def __init__(self, resolution_m: float, params: dict[str, Any]) -> None:
        self.resolution_m = resolution_m
        self.fe, grid, self.interp, self.prof = _split(params)
        _check_front_end(self.fe)
        _check_interpret(self.interp, self.prof)
        self.grid = CarvingMapper(resolution_m, grid)
        self._dirty = False
        self._path = SensorPath()
        self._beamwidth_rad = 0.0  # the widest look's: how far off its axis a miss counts against a reflector
        self._fe_kwargs = {k: (int(v) if k in ("padding", "guard_bins", "training_bins") else float(v))
                           for k, v in self.fe.items()}

    def fork(self) -> CarvingBackend:
        """A backend holding the looks this one keeps for its two passes, nothing
        painted (`CarvingMapper.fork`): its `finish()` maps the looks so far while
        this one goes on taking looks. With `passes` 1 nothing is kept: refused."""
        if int(self.grid.params()["passes"]) < 2:
            raise InputError("passes: 1 keeps no looks to fork (expected 2 or 3)")
        other = object.__new__(CarvingBackend)
        other.__dict__.update(self.__dict__)
        other.grid = self.grid.fork()
        other._path = self._path.copy()
        other._dirty = True
        return other

    # -- front end -------------------------------------------------------------
    def targets_raw(self, raw: np.ndarray, config: Any) -> dict[str, Any]:
        blocks = np.ascontiguousarray(np.atleast_2d(raw), dtype=np.int16)
        return detect_targets_raw(config, blocks, **self._fe_kwargs)

    def targets_profiles(self, range_m: np.ndarray, profiles: np.ndarray, config: Any = None) -> dict[str, Any]:
        """CFAR on ready profiles (no raw IF). The block profile of a multi-ramp
        capture still carries the ramp comb; its independent bins are the bins."""
        r = np.asarray(range_m, dtype=np.float64)
        if r.size < 2:
            raise InputError(f"range_m: {r.size} bins is invalid (expected ≥ 2)")
        bin_m = float(r[1] - r[0])
        if config is not None:
            # c/2B, the range of one 1/T beat step: range per beat Hz (c·T/2B) over T
            resolution = config.range_per_beat_hz_m / config.sweep_duration_s
            lo, hi = float(config.min_range_m), float(config.max_range_m)
        else:
            resolution, lo, hi = bin_m, float(r[0]) + bin_m, float(r[-1])
        fe = {k: v for k, v in self._fe_kwargs.items() if k != "padding"}
        d = detect_targets_profiles(np.ascontiguousarray(np.atleast_2d(profiles), dtype=np.float32),
                                    range_bin_m=bin_m, resolution_m=max(resolution, bin_m), min_range_m=lo,
                                    max_range_m=hi, noise=self.prof["profile_noise"],
                                    db_per_unit=float(self.prof["profile_db_per_unit"]), **fe)
        d["range_m"] = d["range_m"] + float(r[0])
        d["min_range_m"], d["max_range_m"] = lo, hi
        return d

    # -- grid --------------------------------------------------------------------
    def integrate_targets(self, sensor_xy_m, bearing_rad, beamwidth_rad, targets: dict[str, Any]) -> tuple[int, int, int]:
        xy = np.ascontiguousarray(sensor_xy_m, dtype=np.float64).reshape(-1, 2)
        n = xy.shape[0]
        vec = lambda v: np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)))  # noqa: E731
        self._dirty = True
        self._path.add(xy)
        self._beamwidth_rad = max(self._beamwidth_rad, float(np.max(vec(beamwidth_rad), initial=0.0)))
        targets = strong_echoes(targets, float(self.prof["echo_floor_db"]))
        offsets = np.ascontiguousarray(targets["offsets"], dtype=np.int64)
        weight = echo_weights(offsets, np.asarray(targets["snr"], dtype=np.float64), self.prof["echo_weight"])
        falloff_m = float(self.prof["range_falloff_m"])
        if falloff_m > 0:  # off by default: nothing to compute on the mapping's hot path
            weight = weight * range_weights(np.asarray(targets["range_m"], dtype=np.float64), falloff_m)
        return self.grid.integrate_batch(
            xy, vec(bearing_rad), vec(beamwidth_rad), vec(targets["min_range_m"]), vec(targets["max_range_m"]),
            offsets, np.ascontiguousarray(targets["range_m"], dtype=np.float64),
            np.ascontiguousarray(targets["sigma_m"], dtype=np.float64), weight)

    def targets(self, range_m, profiles, raw=None, config=None) -> dict[str, Any]:
        """Detections from the raw IF when it comes with its config, else from the profiles."""
        if raw is not None and config is not None:
            return self.targets_raw(raw, config)
        rng = np.asarray(range_m)
        if rng.ndim != 1:
            raise InputError("range_m: per-row range axes are invalid for arc-carving (expected one shared axis)")
        return self.targets_profiles(rng, profiles, config)

    def integrate(self, xyz, bearing, beamwidth, range_m, profile, raw=None, config=None) -> tuple[int, str | None]:
        t = self.targets(range_m, profile, raw, config)
        ok, bad, cells = self.integrate_targets([xyz[:2]], bearing, beamwidth, t)
        return cells, (None if ok else "skipped")

    def integrate_batch(self, xyz, bearing, beamwidth, range_m, profiles, raw=None, config=None) -> tuple[int, int, int]:
        t = self.targets(range_m, profiles, raw, config)
        return self.integrate_targets(np.asarray(xyz)[:, :2], bearing, beamwidth, t)

    # -- output --------------------------------------------------------------------
    def finish(self) -> None:
        """The second pass over every look so far (and the third with `passes` 3; no-op with 1 or when done)."""
        if self._dirty:
            self.grid.refine()
            self._dirty = False

    def export(self, preview: bool = False) -> dict[str, Any]:
        """The layers; `preview`: of the first pass alone (no second pass run for it)."""
        return self.export_deferred(preview)()

    def export_deferred(self, preview: bool = False) -> Callable[[], dict[str, Any]]:
        """A copy of the evidence now, read into layers when the returned function
        is called: a live viewer copies under its lock and reads (the costly
        part) after releasing it."""
        if not preview:
            self.finish()
        e = self.grid.export()
        path = self._path.snapshot()
        return lambda: self._read(e, path)

    def _read(self, e: dict[str, Any], path_xy_m: np.ndarray) -> dict[str, Any]:
        res = self.resolution_m
        width = self._beamwidth_rad if self._beamwidth_rad > 0 else LAMBDA_BEAMWIDTH_RAD
        layers = interpret_evidence(e["hit"], e["free"], miss_halfwidth_rad=width, **self.interp)
        if e["hit"].shape[0] == 0:
            layers = {k: np.zeros((0, 0), dtype=v.dtype) for k, v in layers.items()}
        else:
            # The robot's own path is free, unless a reflector was seen there.
            been = traversed_mask(path_xy_m, int(e["col_min"]), int(e["row_min"]), layers["occupancy"].shape, res,
                                  float(self.prof["traversed_radius_m"])) & (layers["hit_weight"] < KNOWN_MIN_EVIDENCE)
            layers["occupancy"] = np.where(been, np.minimum(layers["occupancy"], self.interp["p_free_floor"]),
                                           layers["occupancy"]).astype(np.float32)
            layers["known"] = layers["known"] | been
        layers["origin_xy_m"] = np.array([e["col_min"] * res, e["row_min"] * res])
        return layers

    def stats(self) -> dict[str, Any]:
        return dict(self.grid.stats())

    def params(self) -> dict[str, Any]:
        return {**self.fe, **dict(self.grid.params()), **self.interp, **self.prof}
