import math

import numpy as np
import pytest
from radarmap.eval import Grid, evaluate_map, lidar_truth_map, rasterize_segments, truth_scene, wall_segments
from radarmap.measurement import LaserScan, Pose2D


def _box_scans():
    """A robot in the middle of a 6 m × 4 m box, scanning all round."""
    scans = []
    for k, (x, y) in enumerate([(2.0, 2.0), (3.0, 2.0), (4.0, 2.0)]):
        a = -math.pi + np.arange(360) * (2 * math.pi / 360)
        # distance to the walls x=0, x=6, y=0, y=4 along each ray
        c, s = np.cos(a), np.sin(a)
        with np.errstate(divide="ignore"):
            tx = np.where(c > 0, (6 - x) / c, np.where(c < 0, -x / c, np.inf))
            ty = np.where(s > 0, (4 - y) / s, np.where(s < 0, -y / s, np.inf))
        r = np.minimum(tx, ty)
        r[::10] = 30.0  # some no-return beams
        scans.append(LaserScan(t_s=k, robot=Pose2D(x, y, 0.0), angle_min_rad=-math.pi,
                               angle_increment_rad=2 * math.pi / 360, ranges_m=r, max_range_m=30.0))
    return scans


def test_box_truth_and_segments():
    g = lidar_truth_map(_box_scans(), resolution_m=0.1)
    occ = g.known & (g.p >= 0.65)
    r, c, _ = g.cell_of(np.array([2.0, 3.0, 1.0]), np.array([2.0, 2.0, 3.0]))
    assert np.all(g.p[r, c] <= 0.196)  # poses and open floor are free
    ys = g.origin_xy_m[1] + (np.nonzero(occ)[0] + 0.5) * 0.1
    xs = g.origin_xy_m[0] + (np.nonzero(occ)[1] + 0.5) * 0.1
    on_wall = (np.minimum.reduce([np.abs(xs), np.abs(xs - 6), np.abs(ys), np.abs(ys - 4)]) <= 0.11)
    assert occ.sum() > 150 and on_wall.all()
    segs = wall_segments(g)
    total = sum(np.hypot(*(b - a)) for a, b in segs)
    assert 16 < total < 22  # perimeter 20 m
    assert evaluate_map(Grid(rasterize_segments(segs, g).astype(float), np.ones(g.shape, bool),
                             g.origin_xy_m, g.resolution_m), g, tol_m=0.1).recall > 0.95


@pytest.fixture(scope="module")
def intel(request):
    from conftest import shared_data_path
    return shared_data_path("carmen", "intel-corrected.log.gz")


def test_intel_truth_map(intel):
    from radarmap.sources import open_source

    src = open_source(intel)
    g = lidar_truth_map(list(src.measurements()), resolution_m=0.1)
    occ = g.known & (g.p >= 0.65)
    free = g.known & (g.p <= 0.196)
    assert occ.sum() > 3000 and free.sum() > 5 * occ.sum()  # ≈ 7× at 0.1 m
    tr = src.trajectory()
    r, c, inside = g.cell_of(tr.x_m, tr.y_m)
    assert inside.all()
    assert np.mean(free[r, c]) > 0.99  # the robot drove through free space
    # the building is about 30 m across (published map)
    rows, cols = np.nonzero(occ)
    assert 25 < np.ptp(cols) * 0.1 < 45 and 25 < np.ptp(rows) * 0.1 < 45


def test_intel_scene(intel, tmp_path):
    import yaml

    scene = truth_scene(intel, out_dir=tmp_path, raster=True)
    assert scene["name"] == "intel-corrected"
    assert len(scene["walls"]) > 200
    w = scene["walls"][0]
    assert w["material"] == "brick" and len(w["points"]) == 2
    assert scene["sensor"]["mount"]["yaw_deg"] == 90
    assert scene["robot"]["trajectory"]["file"] == "trajectory.csv"
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert lines[0] == "t,x,y,theta" and len(lines) == 911
    loaded = yaml.safe_load((tmp_path / "scene.yaml").read_text())
    assert len(loaded["walls"]) == len(scene["walls"])
    assert scene["raster"]["p"].shape == scene["raster"]["known"].shape
