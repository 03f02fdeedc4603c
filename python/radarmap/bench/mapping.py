"""Mapper throughput (docs/mapper.md, "Performance"), one core.

Conditions (all keys but the `_default_` ones): thesis algorithm with its
defaults (`algorithm="thesis"` explicitly: it is no longer the Mapper's
default), Table 4.1 profiles (145 bins of 0.2 m), 5 cm cells, exact arcs.

- indoor: the built-in `indoor` scene simulated at Table 4.1
  (`Simulator.simulate_batch`, the whole ≈ 61 s run, 50 Hz, sweeping sensor)
  and fed through `Mapper.integrate_batch` into a fresh map per round, so the
  interpretation, the map growth and the normals are those of a real stream.
- open: the open-space worst case of `radarmap_grid::bench` (synthetic
  Table 4.1 profiles without any return, i.e. every beam free out to
  r_max = 25.15 m: ≈ 57 000 cells per measurement, robot turning on the spot).
  The built-in `open` scene (returns out to 25 m, a real stream) is reported as
  `map_measurements_per_s_open_scene` for comparison; it is easier than the
  worst case because beams end at their last target.
- map_cell_updates_per_s: cell updates/s of the open worst case (the cell
  loop dominates there); `map_cell_updates_per_s_indoor` is the indoor stream's.
- Both sides of the bandwidth fraction count bytes the STREAM way: bytes read
  + bytes written.
- copy_bandwidth_bytes_per_s: numpy copy (memcpy) of a buffer twice the size of
  the last-level cache (at least 64 MiB), measured in the same run: 2 × buffer
  per copy (read once, written once; the write-allocate read of the destination
  is not counted). `--quick` caps the buffer at 256 MiB (rough: it may then fit
  a large cache).
- bytes_per_cell_update = bytes_read_per_cell_update +
  bytes_written_per_cell_update, the layer bytes the thesis cell kernel reads
  and writes per update (`Mapper::bytes_{read,written}_per_cell_update`,
  summed from the layer types): it reads p, normal_x, normal_y, a_max, p_min
  (f32) and dir_mask (u16) = 22 and writes p, normal_x, normal_y, a_max (f32)
  and known (u8) = 17, so 39. dir_mask and p_min are written only when a
  cell sees a direction bin for the first time (rare), not counted; the
  per-bin tables and scratch (L1-resident) are not layer bytes.
- map_bandwidth_fraction = map_cell_updates_per_s × bytes_per_cell_update ÷
  copy_bandwidth_bytes_per_s.
- map_measurements_per_s_default_indoor / map_measurements_per_s_default_open:
  the default algorithm (`Mapper(0.05)`, arc-carving, its defaults) fed the
  raw IF of the same built-in `indoor` and `open` scene streams
  (`integrate_batch(..., raw_if=..., config=SensorConfig())`), into a fresh map
  per round, end to end: the front end (`detect_targets_raw`: FFT, CFAR,
  peak refinement) plus the grid update and its second pass over every look
  (`Mapper.finish()`; not the dense export and interpretation, whose cost
  follows the map's area, not the measurements). map_realtime_ratio_default_indoor /
  map_realtime_ratio_default_open = those ÷ realtime_measurements_per_s;
  map_default_over_thesis_indoor = the default's indoor rate ÷ the thesis
  kernel's on the same stream in the same run (compare builds by it: a
  shared machine's load moves both rates alike).
- bayes_measurements_per_s / octomap_measurements_per_s: the same indoor
  stream through the `bayes` and `octomap` backends (octomap on the first
  measurements of the stream only: it is slow).
"""

from __future__ import annotations

import glob
import os

import numpy as np

from radarmap import SensorConfig, _core
from radarmap.bench.timing import best_rate, settings

RESOLUTION_M = 0.05
OCTOMAP_MEASUREMENTS = 200


def _stream(scene: str, n: int | None, cfg) -> dict:
    """World-frame arrays of a simulated run of a built-in scene, with its raw
    IF and config (used by arc-carving, ignored by the other algorithms)."""
    from radarmap import sim

    s = sim.Simulator(sim.builtin_scene(scene), config=cfg, seed=1)
    if n is None:
        n = int(s.duration_s * s.rate_hz)
    b = s.simulate_batch(n)
    robot = np.asarray(b["robot"], dtype=np.float64)
    x, y, th = robot[:, 0], robot[:, 1], robot[:, 2]
    mt = s.mount
    c, si = np.cos(th), np.sin(th)
    xyz = np.stack([x + c * mt.x_m - si * mt.y_m, y + si * mt.x_m + c * mt.y_m, np.full_like(x, mt.z_m)], axis=1)
    return {
        "sensor_xyz_m": xyz,
        "bearing_rad": th + mt.yaw_rad + np.asarray(b["pan_rad"], dtype=np.float64),
        "beamwidth_rad": np.full(n, sim.BEAMWIDTH_RAD),
        "range_m": np.asarray(s.range_m, dtype=np.float64),
        "profiles": np.ascontiguousarray(b["profile"], dtype=np.float32),
        "raw_if": np.ascontiguousarray(b["raw_if"], dtype=np.int16),
        "config": cfg,
    }


def _slice(stream: dict, n: int) -> dict:
    return {k: (v if k in ("range_m", "config") else v[:n]) for k, v in stream.items()}


def _stream_rate(stream: dict, algorithm: str | None, quick: bool) -> tuple[float, float]:
    """(measurements/s, cell updates/s) of mapping the stream into a fresh map;
    algorithm None = the Mapper's default."""
    from radarmap.mapping import Mapper

    n = len(stream["bearing_rad"])
    cells = [0]

    def run() -> int:
        m = Mapper(RESOLUTION_M) if algorithm is None else Mapper(RESOLUTION_M, algorithm)
        cells[0] = m.integrate_batch(**stream)["cells_updated"]
        m.finish()  # arc-carving's second pass belongs to the mapping
        return n

    rate = best_rate(run, **settings(quick))
    return rate, rate * cells[0] / n


def _llc_bytes() -> int:
    best = 0
    for d in glob.glob("/sys/devices/system/cpu/cpu0/cache/index*"):
        try:
            with open(os.path.join(d, "size")) as f:
                s = f.read().strip()
        except OSError:
            continue
        mult = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(s[-1:], 1)
        try:
            best = max(best, int(s.rstrip("KMG")) * mult)
        except ValueError:
            continue
    return best


def copy_bandwidth(quick: bool = False) -> tuple[float, int]:
    """(bytes read + written per second, buffer bytes) of a numpy memcpy of a
    buffer twice the last-level cache (≥ 64 MiB)."""
    size = max(2 * _llc_bytes(), 64 << 20)
    if quick:
        size = min(size, 256 << 20)  # smoke test: less page-faulting, rough number
    src = np.ones(size, dtype=np.uint8)
    dst = np.zeros(size, dtype=np.uint8)  # both touched: no page faults inside the timing

    def run() -> int:
        np.copyto(dst, src)
        return 2 * size

    return best_rate(run, **settings(quick)), size


def bench(quick: bool = False) -> dict:
    cfg = SensorConfig()  # thesis Table 4.1
    realtime = cfg.max_measurement_rate_hz
    out: dict = {}

    indoor = _stream("indoor", 300 if quick else None, cfg)
    rate_in, cells_in = _stream_rate(indoor, "thesis", quick)

    n_open = 100 if quick else 1000

    def run_open() -> int:
        t = _core.grid_throughput("thesis", RESOLUTION_M, None, n_open)
        run_open.last = t
        return n_open

    rate_open = best_rate(run_open, **settings(quick))
    t = run_open.last
    cells_open = rate_open * t["cells_updated"] / t["measurements"]
    bytes_read = int(t["bytes_read_per_cell_update"])
    bytes_written = int(t["bytes_written_per_cell_update"])
    bytes_per_update = int(t["bytes_touched_per_cell_update"])  # = read + written

    open_scene = _stream("open", 300 if quick else None, cfg)
    rate_open_scene, _ = _stream_rate(open_scene, "thesis", quick)

    rate_def_in, _ = _stream_rate(indoor, None, quick)
    rate_def_open, _ = _stream_rate(open_scene, None, quick)

    bandwidth, buf = copy_bandwidth(quick)
    rate_bayes, _ = _stream_rate(indoor, "bayes", quick)

    out.update(
        {
            "realtime_measurements_per_s": realtime,
            "map_measurements_per_s_indoor": rate_in,
            "map_measurements_per_s_open": rate_open,
            "map_measurements_per_s_open_scene": rate_open_scene,
            "map_realtime_ratio_indoor": rate_in / realtime,
            "map_realtime_ratio_open": rate_open / realtime,
            "map_measurements_per_s_default_indoor": rate_def_in,
            "map_measurements_per_s_default_open": rate_def_open,
            "map_realtime_ratio_default_indoor": rate_def_in / realtime,
            "map_realtime_ratio_default_open": rate_def_open / realtime,
            # Measured in the same run, so less moved by the machine's load than either rate.
            "map_default_over_thesis_indoor": rate_def_in / rate_in,
            "map_cell_updates_per_s": cells_open,
            "map_cell_updates_per_s_indoor": cells_in,
            "bytes_per_cell_update": bytes_per_update,
            "bytes_read_per_cell_update": bytes_read,
            "bytes_written_per_cell_update": bytes_written,
            "copy_bandwidth_bytes_per_s": bandwidth,
            "copy_buffer_bytes": buf,
            "map_bandwidth_fraction": cells_open * bytes_per_update / bandwidth,
            "bayes_measurements_per_s": rate_bayes,
        }
    )
    try:
        import pyoctomap  # noqa: F401
    except ImportError:
        out["octomap_measurements_per_s"] = None
        out["octomap_note"] = "pyoctomap not installed (pip install pyoctomap==1.2.2)"
    else:
        rate_oct, _ = _stream_rate(_slice(indoor, OCTOMAP_MEASUREMENTS), "octomap", quick)
        out["octomap_measurements_per_s"] = rate_oct
    return out
