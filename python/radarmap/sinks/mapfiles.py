"""Map files (SPEC §5): ROS map_server pair (map.yaml + map.pgm), a PNG in the
thesis's style, and a lossless map.npz with every layer and its metadata; for
arc-carving maps also walls.geojson, the fitted wall segments (drawn on the PNG).

Grid convention (docs/conventions.md): arrays [row, col], row 0 at the bottom,
origin = lower-left corner of cell (0, 0). map_server stores the top row first.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from radarmap.atomic import atomic_path, write_bytes, write_text
from radarmap.errors import InputError
from radarmap.mapping.mapdata import MapData
from radarmap.yamlio import read_yaml

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196
PGM_UNKNOWN = 205
NPZ_FORMAT = 1
WALL_ALGORITHMS = ("arc-carving",)  # maps that also get walls.geojson


# -- map_server ---------------------------------------------------------------
def occupancy_to_pgm_pixels(occupancy: np.ndarray, known: np.ndarray | None = None) -> np.ndarray:
    """uint8 image, top row first: round(255·(1 − p)) for known cells, 205 unknown."""
    p = np.clip(np.nan_to_num(np.asarray(occupancy, dtype=np.float64), nan=0.5), 0.0, 1.0)
    pix = np.rint(255.0 * (1.0 - p)).astype(np.uint8)
    if known is not None:
        pix[~np.asarray(known, dtype=bool)] = PGM_UNKNOWN
    return np.ascontiguousarray(pix[::-1])


def _stem(stem_or_dir: str | Path) -> Path:
    p = Path(stem_or_dir)
    if p.suffix in (".yaml", ".pgm"):
        return p.with_suffix("")
    if p.is_dir() or str(stem_or_dir).endswith(("/", "\\")):
        return p / "map"
    return p


def write_map_server(
    stem_or_dir: str | Path,
    occupancy: np.ndarray,
    origin_xy_m: tuple[float, float],
    resolution_m: float,
    known: np.ndarray | None = None,
) -> Path:
    """Write <stem>.yaml + <stem>.pgm (a directory means <dir>/map). Returns the yaml path."""
    occ = np.asarray(occupancy)
    if occ.ndim != 2:
        raise InputError(f"occupancy: shape {occ.shape} is invalid (expected 2-D [row, col])")
    if known is not None and np.shape(known) != occ.shape:
        raise InputError(f"known: shape {np.shape(known)} is invalid (expected {occ.shape})")
    if not (np.isfinite(resolution_m) and resolution_m > 0):
        raise InputError(f"resolution_m: {resolution_m} is invalid (expected > 0)")
    stem = _stem(stem_or_dir)
    pgm_path, yaml_path = stem.with_suffix(".pgm"), stem.with_suffix(".yaml")
    pix = occupancy_to_pgm_pixels(occ, known)
    h, w = pix.shape
    write_bytes(pgm_path, f"P5\n# radarmap occupancy, top row first\n{w} {h}\n255\n".encode() + pix.tobytes())
    # Written by hand in map_server's usual layout (origin as a flow list).
    ox, oy = float(origin_xy_m[0]), float(origin_xy_m[1])
    text = (
        f"image: {pgm_path.name}\n"
        "mode: trinary\n"
        f"resolution: {float(resolution_m)!r}\n"
        f"origin: [{ox!r}, {oy!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n"
    )
    write_text(yaml_path, text)
    return yaml_path


def _read_pgm(path: Path) -> np.ndarray:
    """A binary 8-bit PGM (P5, maxval 255) as a (rows, cols) array, top row first."""
    data = path.read_bytes()
    tokens: list[bytes] = []
    i = 0
    while len(tokens) < 4 and i < len(data):
        while data[i : i + 1].isspace():
            i += 1
        if data[i : i + 1] == b"#":
            while data[i : i + 1] not in (b"\n", b""):
                i += 1
            continue
        j = i
        while j < len(data) and not data[j : j + 1].isspace():
            j += 1
        tokens.append(data[i:j])
        i = j
    if len(tokens) < 4 or tokens[0] != b"P5" or not all(t.isdigit() for t in tokens[1:]) or int(tokens[3]) != 255:
        raise InputError(f"{path}: header {b' '.join(tokens)!r} is invalid (expected a binary PGM: P5 width height 255)")
    w, h = int(tokens[1]), int(tokens[2])
    if len(data) - (i + 1) < w * h:
        raise InputError(f"{path}: {len(data) - (i + 1)} pixel bytes is invalid (expected {w} × {h} = {w * h}; truncated?)")
    pix = np.frombuffer(data, dtype=np.uint8, count=w * h, offset=i + 1)
    return pix.reshape(h, w)


def read_map_server(yaml_path: str | Path) -> MapData:
    """A map_server pair back as a MapData (occupancy quantized to 1/255)."""
    yaml_path = Path(yaml_path)
    meta = read_yaml(yaml_path)
    if not isinstance(meta, dict):
        raise InputError(f"{yaml_path}: {type(meta).__name__} is invalid (expected a map_server mapping with image, resolution, origin)")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise InputError(f"{yaml_path}: {key}: missing (expected a map_server map.yaml with image, resolution, origin)")
    try:
        resolution_m = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"][:2]]
    except (TypeError, ValueError, IndexError):
        raise InputError(f"{yaml_path}: resolution {meta['resolution']!r} / origin {meta['origin']!r} is invalid "
                         "(expected a number and [x, y, theta])") from None
    if not (np.isfinite(resolution_m) and resolution_m > 0) or len(origin) != 2:
        raise InputError(f"{yaml_path}: resolution {meta['resolution']!r} / origin {meta['origin']!r} is invalid "
                         "(expected a positive number and [x, y, theta])")
    pix = _read_pgm(yaml_path.parent / str(meta["image"]))[::-1]
    if meta.get("negate", 0):
        pix = 255 - pix
    occ = (1.0 - pix.astype(np.float32) / 255.0).astype(np.float32)
    known = pix != PGM_UNKNOWN
    occ[~known] = 0.5
    return MapData(
        resolution_m=resolution_m,
        origin_xy_m=(origin[0], origin[1]),
        layers={"occupancy": occ, "known": known},
        algorithm="map_server",
    )


# -- npz (lossless) -------------------------------------------------------------
def write_npz(path: str | Path, m: MapData) -> Path:
    arrays: dict[str, Any] = {f"layer_{k}": np.asarray(v) for k, v in m.layers.items()}
    for k, v in m.overlays.items():
        try:
            arrays[f"overlay_{k}"] = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            continue  # overlays that are not arrays stay out of the lossless file
    arrays["meta"] = np.array(
        json.dumps(
            {
                "format": NPZ_FORMAT,
                "resolution_m": m.resolution_m,
                "origin_xy_m": list(m.origin_xy_m),
                "algorithm": m.algorithm,
                "params": m.params,
                "conventions": "arrays [row, col], row 0 at the bottom; origin = lower-left corner of cell (0, 0)",
            }
        )
    )
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return write_bytes(path, buf.getvalue())


def read_npz(path: str | Path) -> MapData:
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            layers = {k[len("layer_"):]: z[k] for k in z.files if k.startswith("layer_")}
            overlays = {k[len("overlay_"):]: z[k] for k in z.files if k.startswith("overlay_")}
        for key in ("resolution_m", "origin_xy_m"):
            if key not in meta:
                raise KeyError(key)
        if "occupancy" not in layers:
            raise KeyError("layer_occupancy")
    except (zipfile.BadZipFile, ValueError, EOFError, KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a radarmap map.npz ({type(exc).__name__}: {exc}; "
                         "expected the layers and metadata `radarmap map` writes)") from None
    return MapData(
        resolution_m=float(meta["resolution_m"]),
        origin_xy_m=(float(meta["origin_xy_m"][0]), float(meta["origin_xy_m"][1])),
        layers=layers,
        algorithm=meta.get("algorithm", ""),
        params=meta.get("params", {}),
        overlays=overlays,
    )


# -- the lot ----------------------------------------------------------------------
def write_map(outdir: str | Path, m: MapData, png: bool = True) -> dict[str, Path]:
    """Write map.yaml, map.pgm, map.png and map.npz into `outdir`; an arc-carving
    map also gets walls.geojson (key "walls"), its walls drawn on map.png."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = {"yaml": write_map_server(outdir / "map", m.occupancy, m.origin_xy_m, m.resolution_m, m.known)}
    paths["pgm"] = outdir / "map.pgm"
    paths["npz"] = write_npz(outdir / "map.npz", m)
    walls = None
    if m.algorithm in WALL_ALGORITHMS:
        from radarmap.mapping.walls import write_walls_geojson

        walls = _walls(m)
        paths["walls"] = write_walls_geojson(outdir / "walls.geojson", walls)
    if png:
        paths["png"] = write_map_png(outdir, m, walls)
    return paths


def _walls(m: MapData) -> list[Any] | None:
    from radarmap.mapping.walls import extract_walls

    return extract_walls(m) if m.algorithm in WALL_ALGORITHMS else None


def write_map_png(outdir: str | Path, m: MapData, walls: list[Any] | None = None) -> Path:
    """`outdir`/map.png, the map's picture (with its fitted walls where the algorithm makes them)."""
    from radarmap.sinks.mappng import write_png

    return write_png(Path(outdir) / "map.png", m, walls=walls if walls is not None else _walls(m))


def read_map(path: str | Path) -> MapData:
    """A map back from map.npz (lossless), a directory holding one, or a map.yaml."""
    p = Path(path)
    if p.is_dir():
        p = p / "map.npz" if (p / "map.npz").exists() else p / "map.yaml"
    if not p.exists():
        raise InputError(f"path: {str(path)!r} is invalid (expected map.npz, map.yaml or a directory with one)")
    if p.suffix == ".npz":
        return read_npz(p)
    if p.suffix == ".yaml":
        return read_map_server(p)
    raise InputError(f"path: {str(path)!r} is invalid (expected .npz or .yaml)")


__all__ = ["write_map", "read_map", "write_map_server", "read_map_server", "write_npz", "read_npz", "atomic_path"]
