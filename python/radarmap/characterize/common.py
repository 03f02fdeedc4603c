"""Shared pieces of the sensor experiments: scenes, the instrument, readings, plots.

Every experiment builds its scene as a dict (radarmap.sim.load_scene), measures
with `Instrument` (a Simulator at fixed gain) and reads levels off mean range
profiles the way the thesis read them off its plots.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from radarmap import SensorConfig
from radarmap.processing import range_profile
from radarmap.sim import Simulator, load_scene

# The AGC normalises every block; comparing levels across measurements (beam
# pattern, materials, incidence) needs one fixed gain, as a bench measurement
# would use. 0 dB keeps the strongest experiment echo far from the rails.
FIXED_GAIN_IF_CHAIN = {"agc_min_gain_db": 0.0, "agc_range_db": 0.0}

SENSOR_HEIGHT_M = 1.3
"""Tripod height of the thesis's sensor experiments (6.1.1)."""


@dataclass
class Settings:
    """What a run of the experiments may change: size and physics overrides."""

    quick: bool = False
    seed: int = 1
    # Merged into every experiment scene (keys: propagation, if_chain, materials).
    overrides: dict = field(default_factory=dict)

    def reps(self, full: int, quick: int) -> int:
        return quick if self.quick else full


def config(samples: int = 288, **kw: Any) -> SensorConfig:
    """Table 4.1 configuration with `samples` (and any other field) changed."""
    return SensorConfig(samples=samples, **kw)


def scene(settings: Settings, name: str, *, walls=(), targets=(), ceiling=None, floor=None, materials=None, fixed_gain=True) -> Any:
    """A scene dict for `load_scene`, with the run's physics overrides merged in."""
    d: dict = {"name": f"characterize-{name}", "walls": list(walls), "targets": list(targets)}
    if ceiling is not None:
        d["ceiling"] = ceiling
    if floor is not None:
        d["floor"] = floor
    mats = dict(materials or {})
    mats.update(copy.deepcopy(settings.overrides.get("materials", {})))
    if mats:
        d["materials"] = mats
    if_chain = dict(FIXED_GAIN_IF_CHAIN) if fixed_gain else {}
    if_chain.update(settings.overrides.get("if_chain", {}))
    if if_chain:
        d["if_chain"] = if_chain
    if settings.overrides.get("propagation"):
        d["propagation"] = dict(settings.overrides["propagation"])
    d["seed"] = settings.seed
    return load_scene(d)


def wall(material: str, a, b) -> dict:
    return {"material": material, "points": [list(map(float, a)), list(map(float, b))]}


def reflector(x_m: float, y_m: float, rcs_dbsm: float = 20.0, **kw: Any) -> dict:
    return {"kind": "corner_reflector", "position": [float(x_m), float(y_m)], "rcs_dbsm": rcs_dbsm, **kw}


class Instrument:
    """A simulated Lambda on a tripod: mean range profiles at a pose."""

    def __init__(self, scene_obj: Any, cfg: SensorConfig, seed: int = 1):
        self.sim = Simulator(scene_obj, config=cfg, seed=seed)
        self.config = cfg
        self.range_m = np.asarray(cfg.range_axis_m(), dtype=np.float64)

    def profiles(self, n: int, x_m: float, y_m: float, yaw_rad: float = 0.0, tilt_rad: float = 0.0,
                 z_m: float = SENSOR_HEIGHT_M, t_s: float = 0.0) -> np.ndarray:
        raw = np.stack([self.sim.measure_at(x_m, y_m, z_m, yaw_rad, tilt_rad, t_s) for _ in range(n)])
        return range_profile(raw, self.config).astype(np.float64)

    def mean_profile(self, n: int, *args: Any, **kw: Any) -> np.ndarray:
        """Mean of `n` magnitude profiles (the thesis averages 10 measurements)."""
        return self.profiles(n, *args, **kw).mean(axis=0)


def reading(profile: np.ndarray, range_axis_m: np.ndarray, at_m: float, half_window_m: float = 0.3) -> float:
    """Level of the object at `at_m`: the largest bin within ±half_window_m. The
    ramp comb puts a target's energy on the nearest comb line, up to 1.5 bins
    off, which is where the thesis read it off its plots."""
    sel = np.abs(range_axis_m - at_m) <= half_window_m
    return float(profile[sel].max())


def db20(x: Any) -> Any:
    return 20.0 * np.log10(np.maximum(np.asarray(x, dtype=np.float64), 1e-12))


def half_power_width_deg(angles_deg: np.ndarray, level_db: np.ndarray, drop_db: float = 3.0) -> float:
    """Full width of the lobe containing the maximum down to −drop_db (linear
    interpolation between samples)."""
    a = np.asarray(angles_deg, float)
    v = np.asarray(level_db, float) - np.max(level_db)
    i0 = int(np.argmax(v))
    thr = -drop_db

    def edge(step: int) -> float:
        i = i0
        while 0 <= i + step < len(v) and v[i + step] >= thr:
            i += step
        j = i + step
        if not 0 <= j < len(v):
            return a[i]
        f = (v[i] - thr) / (v[i] - v[j])
        return a[i] + f * (a[j] - a[i])

    return float(abs(edge(1) - edge(-1)))


# ------------------------------------------------------------------- plots

def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, out_dir: Path | None, name: str) -> str | None:
    if out_dir is None:
        pyplot().close(fig)
        return None
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / name
    fig.savefig(path, dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return str(path)


def deg(x_rad: float) -> float:
    return math.degrees(x_rad)
