"""Wall segments fitted to occupancy grids: geometric truths on synthetic maps,
the GeoJSON file and its reader, and the map writer's walls.geojson / map.png."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.mapping import MapData
from radarmap.mapping.walls import WallSegment, extract_walls, read_walls_geojson, write_walls_geojson
from radarmap.sinks import write_map

RES = 0.05  # m per cell; origin (0, 0), so cell (row, col) covers [col·RES, (col+1)·RES) × [row·RES, …)
FREE, WALL, UNKNOWN = 0.1, 0.95, 0.5


def blank(h: int = 160, w: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(occupancy, known) of an all-unknown h × w map."""
    return np.full((h, w), UNKNOWN, np.float32), np.zeros((h, w), bool)


def as_map(occ: np.ndarray, known: np.ndarray, algorithm: str = "arc-carving") -> MapData:
    return MapData(RES, (0.0, 0.0), {"occupancy": occ, "known": known}, algorithm=algorithm)


def cells(m_per_cell_start: float, m_per_cell_end: float) -> slice:
    """Cell indices covering [start, end) metres."""
    return slice(int(round(m_per_cell_start / RES)), int(round(m_per_cell_end / RES)))


def direction(w: WallSegment) -> np.ndarray:
    d = np.subtract(w.end_xy_m, w.start_xy_m)
    return d / np.linalg.norm(d)


def ends_near(w: WallSegment, a, b, tol_m: float) -> bool:
    ends = [np.array(w.start_xy_m), np.array(w.end_xy_m)]
    return any(np.linalg.norm(p - a) <= tol_m and np.linalg.norm(q - b) <= tol_m for p, q in (ends, ends[::-1]))


def straight_wall_map(free_side: str = "front") -> MapData:
    """Wall cells in the row y ∈ [3, 3.05) for x ∈ [1, 6); free cells on one side, unknown on the other."""
    occ, known = blank()
    free_rows = cells(0, 3) if free_side == "front" else cells(3.05, 8)
    occ[free_rows, :], known[free_rows, :] = FREE, True
    occ[cells(3, 3.05), cells(1, 6)], known[cells(3, 3.05), cells(1, 6)] = WALL, True
    return as_map(occ, known)


# -- geometry ---------------------------------------------------------------------
@pytest.mark.parametrize("free_side, normal", [("front", (0.0, -1.0)), ("behind", (0.0, 1.0))])
def test_one_straight_wall_gives_one_segment_facing_the_free_side(free_side, normal):
    walls = extract_walls(straight_wall_map(free_side))
    assert len(walls) == 1
    w = walls[0]
    assert ends_near(w, (1.0, 3.0), (6.0, 3.0), RES)
    assert np.dot(w.normal_xy, normal) > 0.999 and math.isclose(math.hypot(*w.normal_xy), 1.0)
    assert math.isclose(w.length_m, 5.0, abs_tol=RES) and w.support_cells == 100 and w.rms_m < 1e-9


def test_l_corner_gives_two_perpendicular_segments_meeting_at_the_corner():
    # Arms along y = 2 (x 2…7 m) and x = 2 (y 2…6 m); free inside the L, unknown outside.
    occ, known = blank()
    occ[cells(2, 8), cells(2, 10)], known[cells(2, 8), cells(2, 10)] = FREE, True
    occ[cells(2, 2.05), cells(2, 7)] = WALL
    occ[cells(2, 6), cells(2, 2.05)] = WALL
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == 2
    horiz, vert = sorted(walls, key=lambda w: abs(direction(w)[1]))
    angle_deg = math.degrees(math.acos(abs(np.dot(direction(horiz), direction(vert)))))
    assert abs(angle_deg - 90.0) < 1.0
    # The two lines cross within 2 cells of the corner, and each segment ends there.
    p, q = np.array(horiz.start_xy_m), np.array(vert.start_xy_m)
    s = np.linalg.solve(np.column_stack([direction(horiz), -direction(vert)]), q - p)
    crossing = p + s[0] * direction(horiz)
    assert np.linalg.norm(crossing - (2.0, 2.0)) <= 2 * RES
    assert ends_near(horiz, (2.0, 2.0), (7.0, 2.0), 2 * RES) and ends_near(vert, (2.0, 2.0), (2.0, 6.0), 2 * RES)
    assert np.dot(horiz.normal_xy, (0, 1)) > 0.99 and np.dot(vert.normal_xy, (1, 0)) > 0.99


@pytest.mark.parametrize("seed", range(5))
def test_noisy_wall_is_still_one_segment(seed):
    # The straight wall with each cell moved up or down by up to one cell.
    rng = np.random.default_rng(seed)
    occ, known = blank()
    occ[cells(0, 2.95), :], known[cells(0, 2.95), :] = FREE, True
    row0 = cells(3, 3.05).start
    for col in range(cells(1, 6).start, cells(1, 6).stop):
        r = row0 + int(rng.integers(-1, 2))
        occ[r, col], known[r, col] = WALL, True
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == 1
    w = walls[0]
    assert w.rms_m < RES
    assert ends_near(w, (1.0, 3.0), (6.0, 3.0), 1.5 * RES)
    assert np.dot(w.normal_xy, (0, -1)) > 0.99


def test_empty_maps_give_no_walls():
    occ, known = blank()
    assert extract_walls(as_map(occ, known)) == []  # all unknown
    occ[:], known[:] = FREE, True
    assert extract_walls(as_map(occ, known)) == []  # all free
    assert extract_walls(as_map(*blank(0, 0))) == []
    occ[:] = WALL
    assert extract_walls(as_map(occ, np.zeros_like(known))) == []  # "occupied" but never seen


@pytest.mark.parametrize("gap_cells, n_walls", [(3, 1), (6, 2)])
def test_a_gap_up_to_three_cells_is_bridged(gap_cells, n_walls):
    occ, known = blank()
    occ[cells(0, 3), :], known[cells(0, 3), :] = FREE, True
    row = cells(3, 3.05).start
    first = cells(1, 3)
    second = slice(first.stop + gap_cells, first.stop + gap_cells + 40)
    for run in (first, second):
        occ[row, run], known[row, run] = WALL, True
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == n_walls
    assert sum(w.support_cells for w in walls) == 80


def test_short_runs_are_dropped_and_defaults_follow_the_resolution():
    occ, known = blank()
    occ[60, 20:24], known[60, 20:24] = WALL, True  # 4 cells < 5 cells
    m = as_map(occ, known)
    assert extract_walls(m) == []
    assert len(extract_walls(m, min_length_m=4 * RES)) == 1
    # The same picture at 10 cm cells: the defaults scale, so the result is the same in cells.
    coarse = MapData(2 * RES, (0.0, 0.0), {"occupancy": occ, "known": known}, algorithm="arc-carving")
    assert extract_walls(coarse) == []


def test_diagonal_wall_has_its_direction():
    occ, known = blank()
    known[:] = True
    occ[:] = FREE
    angle = math.radians(30.0)
    for t in np.arange(0.0, 4.0, RES / 4):
        x, y = 2.0 + t * math.cos(angle), 1.0 + t * math.sin(angle)
        occ[int(y / RES), int(x / RES)] = WALL
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == 1
    w = walls[0]
    assert abs(math.degrees(math.atan2(*direction(w)[::-1])) - 30.0) < 1.0
    assert math.isclose(w.length_m, 4.0, abs_tol=2 * RES) and w.rms_m < 0.5 * RES


def test_thick_blurred_wall_gives_one_segment_along_its_middle():
    # A radar-like wall: nine cells thick, p(O) highest in the middle (y = 4.025 m).
    occ, known = blank()
    occ[:], known[:] = FREE, True
    rows = np.arange(occ.shape[0])
    middle = cells(4, 4.05).start
    profile = np.clip(0.98 - 0.04 * np.abs(rows - middle) ** 1.5, 0.0, 1.0)
    band = np.abs(rows - middle) <= 4
    occ[np.ix_(band, np.arange(40, 160))] = profile[band, None]
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == 1
    w = walls[0]
    assert abs(w.start_xy_m[1] - 4.025) < RES and abs(w.end_xy_m[1] - 4.025) < RES
    assert math.isclose(w.length_m, 6.0, abs_tol=2 * RES)


def test_room_gives_four_walls_with_normals_inwards():
    occ, known = blank()
    inside = (cells(1.05, 6), cells(1.05, 8))
    occ[inside], known[inside] = FREE, True
    for sl in ((cells(1, 1.05), cells(1, 8.05)), (cells(6, 6.05), cells(1, 8.05)),
               (cells(1, 6.05), cells(1, 1.05)), (cells(1, 6.05), cells(8, 8.05))):
        occ[sl], known[sl] = WALL, True
    walls = extract_walls(as_map(occ, known))
    assert len(walls) == 4
    centre = np.array([4.5, 3.5])
    for w in walls:
        mid = (np.array(w.start_xy_m) + np.array(w.end_xy_m)) / 2
        assert np.dot(w.normal_xy, centre - mid) > 0
    assert sorted(w.length_m for w in walls) == pytest.approx([5.05, 5.05, 7.05, 7.05], abs=2 * RES)


@pytest.mark.parametrize("kwargs", [{"tolerance_m": 0}, {"min_length_m": -1.0}, {"max_gap_m": float("nan")},
                                    {"occupied_thresh": 1.5}])
def test_bad_parameters_are_named(kwargs):
    (name,) = kwargs
    with pytest.raises(InputError, match=f"{name}: .* is invalid"):
        extract_walls(straight_wall_map(), **kwargs)


# -- GeoJSON -----------------------------------------------------------------------
def _some_walls() -> list[WallSegment]:
    return extract_walls(straight_wall_map()) + [
        WallSegment((0.1, -2.0), (0.1, 1.0 / 3.0), (-1.0, 0.0), 2.0 + 1.0 / 3.0, 7, 0.0125),
    ]


def test_geojson_round_trip_preserves_the_segments(tmp_path):
    walls = _some_walls()
    path = write_walls_geojson(tmp_path / "walls.geojson", walls)
    assert read_walls_geojson(path) == walls
    doc = json.loads(path.read_text())
    assert doc["type"] == "FeatureCollection" and "local Cartesian" in doc["properties"]["crs"]
    f = doc["features"][0]
    assert f["geometry"] == {"type": "LineString", "coordinates": [list(walls[0].start_xy_m), list(walls[0].end_xy_m)]}
    assert set(f["properties"]) == {"length_m", "normal_xy", "support_cells", "rms_m"}
    assert read_walls_geojson(write_walls_geojson(tmp_path / "none.geojson", [])) == []
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def _feature_edit(doc, field, value):
    feat = doc["features"][0]
    if field == "coordinates":
        feat["geometry"]["coordinates"] = value
    elif field == "geometry.type":
        feat["geometry"]["type"] = value
    elif value is KeyError:
        del feat["properties"][field]
    else:
        feat["properties"][field] = value


@pytest.mark.parametrize("field, value, named", [
    ("normal_xy", [1.0, 1.0], "features[0].properties.normal_xy: [1.0, 1.0] is invalid (expected a unit vector"),
    ("support_cells", "many", "features[0].properties.support_cells: 'many' is invalid (expected a whole number"),
    ("rms_m", -0.1, "features[0].properties.rms_m: -0.1 is invalid (expected a finite number ≥ 0)"),
    ("length_m", 7.5, "features[0].properties.length_m: 7.5 is invalid (expected the distance between"),
    ("rms_m", KeyError, "features[0].properties.rms_m: missing"),
    ("geometry.type", "Point", "features[0].geometry.type: 'Point' is invalid (expected 'LineString')"),
    ("coordinates", [[1.0, 3.0]], "features[0].geometry.coordinates: [[1.0, 3.0]] is invalid (expected two positions"),
    ("coordinates", [[1.0, "3"], [6.0, 3.0]], "features[0].geometry.coordinates[0][1]: '3' is invalid"),
])
def test_malformed_geojson_names_file_field_and_value(tmp_path, field, value, named):
    path = write_walls_geojson(tmp_path / "walls.geojson", _some_walls())
    doc = json.loads(path.read_text())
    _feature_edit(doc, field, value)
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError) as err:
        read_walls_geojson(path)
    assert str(err.value).startswith(f"{path}: ") and named in str(err.value)


@pytest.mark.parametrize("text, named", [
    ("{not json", "not JSON"),
    ('{"type": "Feature"}', "type: 'Feature' is invalid (expected 'FeatureCollection')"),
    ('{"type": "FeatureCollection", "features": 3}', "features: 3 is invalid"),
])
def test_not_a_walls_file_is_named(tmp_path, text, named):
    path = tmp_path / "walls.geojson"
    path.write_text(text)
    with pytest.raises(InputError, match=str(path)) as err:
        read_walls_geojson(path)
    assert named in str(err.value)
    with pytest.raises(InputError, match="cannot be read"):
        read_walls_geojson(tmp_path / "missing.geojson")


# -- the map writer ----------------------------------------------------------------
def test_write_map_of_arc_carving_writes_walls_and_png(tmp_path):
    from PIL import Image

    m = straight_wall_map()
    paths = write_map(tmp_path, m)
    assert paths["walls"] == tmp_path / "walls.geojson"
    assert read_walls_geojson(paths["walls"]) == extract_walls(m)
    assert len(read_walls_geojson(paths["walls"])) == 1
    with Image.open(paths["png"]) as im:
        assert im.format == "PNG" and im.size[0] > 400
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_write_map_of_other_algorithms_writes_no_walls(tmp_path):
    m = straight_wall_map()
    for algorithm in ("thesis", "bayes", "octomap", ""):
        out = tmp_path / (algorithm or "none")
        paths = write_map(out, MapData(m.resolution_m, m.origin_xy_m, m.layers, algorithm=algorithm))
        assert "walls" not in paths and not (out / "walls.geojson").exists()
        assert {p.name for p in paths.values()} == {"map.yaml", "map.pgm", "map.npz", "map.png"}


def test_the_picture_shows_the_known_cells_and_the_trajectory_not_every_touched_cell():
    # A 40 m array (a look without echoes touches cells out to its maximum
    # range) of which a 4 m room is known; the trajectory leaves the room.
    res, n = 0.1, 400
    occ = np.full((n, n), 0.5, dtype=np.float32)
    known = np.zeros((n, n), dtype=bool)
    known[100:140, 200:240] = True  # x 0 … 4 m, y −10 … −6 m with the origin at (−20, −20)
    m = MapData(res, (-20.0, -20.0), {"occupancy": occ, "known": known},
                overlays={"trajectory_xy_m": np.array([[1.0, -8.0], [6.0, -8.0]])})
    assert m.view_extent_m(margin_m=1.0) == pytest.approx((-1.0, 7.0, -11.0, -5.0))
    assert m.view_extent_m(margin_m=30.0) == pytest.approx(m.extent_m()), "never beyond the array"
    nothing = MapData(res, (0.0, 0.0), {"occupancy": occ, "known": np.zeros_like(known)})
    assert nothing.view_extent_m() == nothing.extent_m()
