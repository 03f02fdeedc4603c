"""`Mapper`: one front for the arc-carving (default), thesis, bayes (Rust) and
octomap (Python) mappers."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from radarmap._core import GridMapper
from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData
from radarmap.measurement import LaserScan, Measurement, OdometryPose

ALGORITHMS = ("arc-carving", "thesis", "bayes", "octomap")
DEFAULT_ALGORITHM = "arc-carving"

# Python-level skip reasons on top of the Rust ones.
UNSORTED_TIME = "unsorted_time"
# Records that are not radar measurements (laser scans, odometry poses): skipped.
NOT_RADAR = "not_radar"


def _check_algorithm(algorithm: str) -> None:
    if algorithm not in ALGORITHMS:
        raise InputError(f"algorithm: {algorithm!r} is invalid (expected one of {', '.join(ALGORITHMS)})")


def default_params(algorithm: str) -> dict[str, Any]:
    """The effective defaults of an algorithm (thesis values or documented choices)."""
    _check_algorithm(algorithm)
    if algorithm == "arc-carving":
        from radarmap.mapping.carving import default_params as carving_defaults

        return carving_defaults()
    if algorithm == "octomap":
        from radarmap.mapping.octomap_baseline import OCTOMAP_DEFAULTS

        return dict(OCTOMAP_DEFAULTS)
    return dict(GridMapper.default_params(algorithm))


def _check_params(algorithm: str, params: dict[str, Any]) -> None:
    allowed = list(default_params(algorithm))
    for name in params:
        if name not in allowed:
            raise InputError(
                f"parameter: {name!r} is unknown for algorithm {algorithm} (expected one of {', '.join(allowed)})"
            )


def _arrays(export: dict[str, Any]) -> dict[str, np.ndarray]:
    """The layers of a backend's export (its array entries)."""
    return {k: v for k, v in export.items() if isinstance(v, np.ndarray)}


def _origin(export: dict[str, Any]) -> tuple[float, float]:
    o = export["origin_xy_m"]
    return (float(o[0]), float(o[1]))


class _RustBackend:
    """The thesis and bayes mappers: they read the profile (`raw`, `config` unused)."""

    def __init__(self, resolution_m: float, algorithm: str, params: dict[str, Any]) -> None:
        self.grid = GridMapper(resolution_m, algorithm, params)

    def integrate(self, xyz, bearing, beamwidth, range_m, profile, raw=None, config=None) -> tuple[int, str | None]:
        return self.grid.integrate(xyz, bearing, beamwidth, range_m, profile)

    def integrate_batch(self, xyz, bearing, beamwidth, range_m, profiles, raw=None, config=None) -> tuple[int, int, int]:
        return self.grid.integrate_batch(xyz, bearing, beamwidth, range_m, profiles)

    def finish(self) -> None:
        """Nothing deferred: every update is done when integrated."""

    def export(self, preview: bool = False) -> dict[str, Any]:
        return self.grid.export()

    def stats(self) -> dict[str, Any]:
        return self.grid.stats()

    def params(self) -> dict[str, Any]:
        return dict(self.grid.params())


class Mapper:
    """Occupancy-grid mapper. `algorithm` is arc-carving (default) | thesis |
    bayes | octomap; `params` override the defaults (`default_params(algorithm)`);
    unknown names raise InputError. arc-carving reads the raw IF when a
    measurement carries it with its config (else its profile)."""

    def __init__(self, resolution_m: float = 0.05, algorithm: str = DEFAULT_ALGORITHM, **params: Any) -> None:
        _check_algorithm(algorithm)
        if not (isinstance(resolution_m, (int, float)) and math.isfinite(resolution_m) and 0.001 <= resolution_m <= 10):
            raise InputError(f"resolution_m: {resolution_m!r} is invalid (expected 0.001 … 10 m)")
        _check_params(algorithm, params)
        self.algorithm = algorithm
        self._resolution_m = float(resolution_m)
        if algorithm == "octomap":
            from radarmap.mapping.octomap_baseline import OctomapBackend

            self._backend = OctomapBackend(self._resolution_m, params)
        elif algorithm == "arc-carving":
            from radarmap.mapping.carving import CarvingBackend

            self._backend = CarvingBackend(self._resolution_m, params)
        else:
            self._backend = _RustBackend(self._resolution_m, algorithm, params)
        self._last_t_s = -math.inf
        self._py_skipped: dict[str, int] = {UNSORTED_TIME: 0}
        self._not_radar = 0
        self._cache: dict[str, Any] | None = None

    # -- input -------------------------------------------------------------
    def integrate(self, m: Measurement | LaserScan) -> int:
        """Integrate one Measurement. Laser scans and odometry poses (what
        `Simulator.run()` and the log readers yield beside measurements) are
        skipped and counted as `not_radar`. Returns cells updated; a bad
        measurement is skipped and counted in `stats`."""
        if isinstance(m, (LaserScan, OdometryPose)):
            self._not_radar += 1
            return 0
        if not isinstance(m, Measurement):
            raise InputError(f"measurement: {type(m).__name__} is invalid (expected radarmap.measurement.Measurement)")
        if m.t_s < self._last_t_s:
            self._py_skipped[UNSORTED_TIME] += 1
            return 0
        self._last_t_s = m.t_s
        sx, sy = m.sensor_xy_m
        return self.integrate_arrays((sx, sy, m.mount.z_m), m.bearing_rad, m.beamwidth_rad, m.range_m, m.profile,
                                     raw_if=m.raw_if, config=m.config)

    def integrate_measurements(self, ms: list[Measurement]) -> None:
        """A list of measurements: in one batch call when they share one range
        axis (the raw IF too, when every one carries it with one config), else
        one at a time."""
        if not ms or len({len(m.range_m) for m in ms}) != 1:
            for m in ms:
                self.integrate(m)
            return
        xyz = np.array([(*m.sensor_xy_m, m.mount.z_m) for m in ms])
        bearing = np.array([m.bearing_rad for m in ms])
        width = np.array([m.beamwidth_rad for m in ms])
        prof = np.stack([np.asarray(m.profile, dtype=np.float32) for m in ms])
        raw, config = None, ms[0].config
        if config is not None and all(m.raw_if is not None and m.config is config for m in ms):
            raw = np.stack([np.asarray(m.raw_if, dtype=np.int16) for m in ms])
        self.integrate_batch(xyz, bearing, width, np.asarray(ms[0].range_m, dtype=np.float64), prof,
                             raw_if=raw, config=config if raw is not None else None)

    def integrate_arrays(self, sensor_xyz_m, bearing_rad: float, beamwidth_rad: float, range_m, profile,
                         raw_if=None, config=None) -> int:
        """Integrate one measurement given as plain values (world frame, radians).
        `raw_if` with its `config` lets arc-carving process the raw IF."""
        xyz = tuple(float(v) for v in sensor_xyz_m)
        if len(xyz) != 3:
            raise InputError(f"sensor_xyz_m: {len(xyz)} values is invalid (expected 3)")
        r = np.ascontiguousarray(range_m, dtype=np.float64).reshape(-1)
        a = np.ascontiguousarray(profile, dtype=np.float32).reshape(-1)
        cells, _why = self._backend.integrate(xyz, float(bearing_rad), float(beamwidth_rad), r, a,
                                              raw=raw_if, config=config)
        self._cache = None
        return int(cells)

    def integrate_batch(self, sensor_xyz_m, bearing_rad, beamwidth_rad, range_m, profiles, t_s=None,
                        raw_if=None, config=None) -> dict[str, int]:
        """n measurements at once: sensor_xyz_m (n, 3), bearing_rad (n,),
        beamwidth_rad (n,) or a scalar, range_m (bins,) or (n, bins), profiles
        (n, bins). `t_s` (n,), if given, must not decrease. arc-carving uses
        `raw_if` (n, samples) int16 with its `config` when given."""
        xyz = np.ascontiguousarray(sensor_xyz_m, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[1] != 3:
            raise InputError(f"sensor_xyz_m: shape {xyz.shape} is invalid (expected (n, 3))")
        n = xyz.shape[0]
        prof = np.ascontiguousarray(profiles, dtype=np.float32)
        if prof.ndim != 2 or prof.shape[0] != n:
            raise InputError(f"profiles: shape {prof.shape} is invalid (expected ({n}, bins))")
        bearing = np.ascontiguousarray(np.broadcast_to(np.asarray(bearing_rad, dtype=np.float64), (n,)))
        width = np.ascontiguousarray(np.broadcast_to(np.asarray(beamwidth_rad, dtype=np.float64), (n,)))
        rng = np.ascontiguousarray(range_m, dtype=np.float64)
        if t_s is not None:
            t = np.asarray(t_s, dtype=np.float64)
            if t.shape != (n,):
                raise InputError(f"t_s: shape {t.shape} is invalid (expected ({n},))")
            bad = np.flatnonzero(np.diff(t) < 0)
            if bad.size:
                i = int(bad[0]) + 1
                raise InputError(f"t_s: {t[i]} at index {i} is invalid (expected >= {t[i - 1]}, time order)")
            if n and t[0] < self._last_t_s:
                raise InputError(f"t_s: {t[0]} at index 0 is invalid (expected >= {self._last_t_s}, time order)")
            if n:
                self._last_t_s = float(t[-1])
        integrated, skipped, cells = self._backend.integrate_batch(xyz, bearing, width, rng, prof,
                                                                   raw=raw_if, config=config)
        self._cache = None
        return {"integrated": int(integrated), "skipped": int(skipped), "cells_updated": int(cells)}

    def clip_to_cells(self, col0: int, row0: int, col1: int, row1: int) -> None:
        """From now on update only cells col0 … col1, row0 … row1 (inclusive; cell
        (col, row) covers x ∈ [col·res, (col+1)·res)): the mapper of one work unit of
        tile-parallel mapping. thesis and bayes only (their cell updates are
        independent of each other, so the box's cells come out as without the clip)."""
        if not isinstance(self._backend, _RustBackend):
            raise InputError(f"clip: algorithm {self.algorithm} is invalid (expected thesis or bayes)")
        self._backend.grid.set_clip((int(col0), int(row0), int(col1), int(row1)))
        self._cache = None

    def fork(self) -> Mapper:
        """arc-carving (two passes): a Mapper holding every look so far, its
        passes not yet run, while this one goes on taking looks — the live view
        of the two-pass map runs them on the fork, outside the viewer's lock."""
        fork = getattr(self._backend, "fork", None)
        if fork is None:
            raise InputError(f"fork: algorithm {self.algorithm} is invalid (expected arc-carving)")
        other = object.__new__(Mapper)
        other.__dict__.update(self.__dict__)
        other._backend = fork()
        other._py_skipped = dict(self._py_skipped)
        other._cache = None
        return other

    # -- output ------------------------------------------------------------
    def finish(self) -> None:
        """Run what the algorithm defers to the end now (arc-carving's second
        pass over every look); `layers()` and `map()` call it. Integrating
        more afterwards is fine: the next export runs it again over all looks."""
        self._backend.finish()

    def _export(self) -> dict[str, Any]:
        if self._cache is None:
            self._cache = self._backend.export()
        return self._cache

    def occupancy(self) -> np.ndarray:
        """p(O) over the bounding box of touched cells, [row, col], row 0 at the bottom."""
        return self._export()["occupancy"]

    def layers(self) -> dict[str, np.ndarray]:
        """Every layer: occupancy, known, and for thesis/bayes normal_x, normal_y,
        a_max, direction_mask, p_min."""
        return _arrays(self._export())

    @property
    def origin_xy_m(self) -> tuple[float, float]:
        return _origin(self._export())

    @property
    def resolution_m(self) -> float:
        return self._resolution_m

    @property
    def stats(self) -> dict[str, Any]:
        s = dict(self._backend.stats())
        skipped = dict(s.get("skipped", {}))
        skipped.update(self._py_skipped)
        s["skipped"] = skipped
        s["skipped_total"] = sum(skipped.values())
        s[NOT_RADAR] = self._not_radar
        return s

    @property
    def params(self) -> dict[str, Any]:
        """Effective parameters (for config.yaml)."""
        return self._backend.params()

    def map(self, overlays: dict | None = None, preview: bool = False) -> MapData:
        """The current map as a MapData (for radarmap.sinks.mapfiles). `preview`:
        without running what the algorithm defers to the end (arc-carving's
        second pass: a live viewer's frequent redraws would replay every look)."""
        e = self._backend.export(preview=True) if preview and self._cache is None else self._export()
        return self._map_data(e, self.params, overlays)

    def _map_data(self, e: dict[str, Any], params: dict[str, Any], overlays: dict | None) -> MapData:
        return MapData(resolution_m=self._resolution_m, origin_xy_m=_origin(e),
                       layers={k: np.array(v) for k, v in _arrays(e).items()}, algorithm=self.algorithm,
                       params=params, overlays=dict(overlays or {}))

    def map_deferred(self, overlays: dict | None = None, preview: bool = False) -> Callable[[], MapData]:
        """`map()` in two steps: what must see the mapper (a copy of its state) now,
        the rest — arc-carving's reading of its evidence, most of the export's
        time — when the returned function is called. A live viewer holds its
        lock for the first step only, so measurements keep arriving meanwhile."""
        params, overlays = self.params, dict(overlays or {})
        deferred = getattr(self._backend, "export_deferred", None)
        if self._cache is None and deferred is not None:
            read = deferred(preview)
            return lambda: self._map_data(read(), params, overlays)
        m = self.map(overlays, preview)
        return lambda: m
