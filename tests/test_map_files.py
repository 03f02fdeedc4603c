"""Map files: map_server pair checked with an independent reader, lossless npz
round trip, PNG, atomic writes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from radarmap.mapping import MapData, Mapper
from radarmap.sinks import read_map, write_map, write_map_server
from test_map_helpers import measurement


def independent_map_server_reader(yaml_path: Path):
    """Parse map.yaml line by line and a P5 pgm by hand (no project code)."""
    meta = {}
    for line in yaml_path.read_text().splitlines():
        if ":" in line:
            k, v = line.split(":", 1)
            meta[k.strip()] = v.strip()
    origin = [float(t) for t in meta["origin"].strip("[]").split(",")]
    data = (yaml_path.parent / meta["image"]).read_bytes()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos] in b" \t\r\n":
            pos += 1
        if data[pos] == ord("#"):
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while data[end] not in b" \t\r\n":
            end += 1
        fields.append(data[pos:end].decode())
        pos = end
    assert fields[0] == "P5" and fields[3] == "255"
    w, h = int(fields[1]), int(fields[2])
    pixels = list(data[pos + 1 : pos + 1 + w * h])
    assert len(pixels) == w * h
    rows_top_first = [pixels[r * w : (r + 1) * w] for r in range(h)]
    return meta, origin, w, h, rows_top_first


def test_map_server_origin_and_row_order(tmp_path):
    # A 3 × 4 map: row 0 (bottom) has one occupied cell at col 1; top row unknown.
    occ = np.full((3, 4), 0.2, np.float32)
    occ[0, 1] = 1.0
    known = np.ones((3, 4), bool)
    known[2, :] = False
    y = write_map_server(tmp_path / "truth", occ, (-1.5, 2.25), 0.1, known)
    assert y == tmp_path / "truth.yaml"
    meta, origin, w, h, rows = independent_map_server_reader(y)
    assert (w, h) == (4, 3)
    assert origin == [-1.5, 2.25, 0.0]
    assert float(meta["resolution"]) == 0.1
    assert meta["negate"] == "0" and float(meta["occupied_thresh"]) == 0.65 and float(meta["free_thresh"]) == 0.196
    assert rows[0] == [205] * 4  # top row first: the unknown row
    assert rows[2] == [204, 0, 204, 204]  # bottom row last; round(255·0.8) = 204, occupied = 0
    # map_server's reading of the occupied pixel: world x of its centre.
    col = rows[2].index(0)
    assert math.isclose(origin[0] + (col + 0.5) * 0.1, -1.35)
    assert math.isclose(origin[1] + (h - 1 - 2 + 0.5) * 0.1, 2.30)


def test_write_map_server_into_directory(tmp_path):
    out = write_map_server(tmp_path, np.full((2, 2), 0.5), (0, 0), 0.05)
    assert out == tmp_path / "map.yaml" and (tmp_path / "map.pgm").exists()


def _real_map() -> MapData:
    m = Mapper(algorithm="thesis")
    for s in range(40):
        m.integrate(measurement(0.1 * s, 0.0, 0.15 * s, targets_m=[3.0], seed=s))
    traj = np.array([[0.1 * s, 0.0] for s in range(40)])
    beams = np.array([[0.0, 0.0, 0.3, math.radians(26), 3.0]])
    return m.map(overlays={"trajectory_xy_m": traj, "beams": beams, "laser_xy_m": np.array([[3.0, 0.1], [3.0, 0.2]])})


def test_round_trip_is_lossless(tmp_path):
    m = _real_map()
    paths = write_map(tmp_path / "out", m)
    assert {p.name for p in paths.values()} == {"map.yaml", "map.pgm", "map.npz", "map.png"}
    back = read_map(tmp_path / "out")
    assert back.resolution_m == m.resolution_m and back.origin_xy_m == m.origin_xy_m
    assert back.algorithm == "thesis" and back.params == m.params
    assert set(back.layers) == set(m.layers) >= {"occupancy", "known", "normal_x", "normal_y", "a_max", "direction_mask", "p_min"}
    for k, v in m.layers.items():
        assert back.layers[k].dtype == v.dtype
        np.testing.assert_array_equal(back.layers[k], v)
    np.testing.assert_array_equal(back.overlays["trajectory_xy_m"], m.overlays["trajectory_xy_m"])


def test_map_server_pair_matches_npz_and_independent_reader(tmp_path):
    m = _real_map()
    write_map(tmp_path, m, png=False)
    meta, origin, w, h, rows = independent_map_server_reader(tmp_path / "map.yaml")
    assert (h, w) == m.shape
    assert origin[:2] == list(m.origin_xy_m)
    pix = np.array(rows[::-1])  # back to row 0 at the bottom
    expect = np.where(m.known, np.rint(255 * (1 - m.occupancy.astype(np.float64))), 205)
    np.testing.assert_array_equal(pix, expect)
    ys = read_map(tmp_path / "map.yaml")
    assert ys.origin_xy_m == m.origin_xy_m
    np.testing.assert_array_equal(ys.known, m.known & (expect != 205))


def test_png_is_an_image_and_no_temporary_files_are_left(tmp_path):
    from PIL import Image

    write_map(tmp_path, _real_map())
    with Image.open(tmp_path / "map.png") as im:
        assert im.format == "PNG" and im.size[0] > 400
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_failed_write_leaves_no_half_file(tmp_path, monkeypatch):
    from radarmap import atomic

    target = tmp_path / "map.npz"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("disk full")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["map.npz"]


def test_read_map_names_a_missing_path(tmp_path):
    from radarmap.errors import InputError

    with pytest.raises(InputError, match="path:"):
        read_map(tmp_path / "nope.npz")
