import csv
import math

import numpy as np
import pytest
from PIL import Image
from radarmap.errors import LogError
from radarmap.sources import OxfordRadarSource, open_source
from radarmap.sources.oxford import BIN_M


def _write_scan(path, t0_us, n_az=8, n_bins=20, seed=0):
    rng = np.random.default_rng(seed)
    raw = np.zeros((n_az, 11 + n_bins), dtype=np.uint8)
    t = t0_us + np.arange(n_az, dtype=np.int64) * 1000
    enc = (np.arange(n_az) * (5600 // n_az)).astype("<u2")
    raw[:, 0:8] = t.astype("<i8").view(np.uint8).reshape(n_az, 8)
    raw[:, 8:10] = enc.view(np.uint8).reshape(n_az, 2)
    raw[:, 10] = 255
    raw[:, 11:] = rng.integers(0, 256, size=(n_az, n_bins), dtype=np.uint8)
    Image.fromarray(raw).save(path)
    return t, enc, raw[:, 11:]


def _tiny_dir(tmp_path, n_scans=3, gt=True):
    d = tmp_path / "ox"
    (d / "radar").mkdir(parents=True)
    stamps = [1_000_000 + 250_000 * i for i in range(n_scans)]
    content = [_write_scan(d / "radar" / f"{s}.png", s, seed=i) for i, s in enumerate(stamps)]
    (d / "radar.timestamps").write_text("".join(f"{s} 1\n" for s in stamps))
    if gt:
        (d / "gt").mkdir()
        with open(d / "gt" / "radar_odometry.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["source_timestamp", "destination_timestamp", "x", "y", "z", "roll", "pitch",
                        "yaw", "source_radar_timestamp", "destination_radar_timestamp"])
            prev = 750_000
            for s in stamps:  # 2 m forward, 0.1 rad to the right (Oxford yaw is clockwise)
                w.writerow([s + 4000, prev + 4000, 2.0, 0.0, 0, 0, 0, 0.1, s, prev])
                prev = s
    return d, stamps, content


def test_synthetic_round_trip(tmp_path):
    d, stamps, content = _tiny_dir(tmp_path)
    src = open_source(d)
    assert isinstance(src, OxfordRadarSource)
    ms = list(src.measurements())
    assert len(ms) == 3 * 8 == src.metadata["n_records"]
    for i, (t, enc, power) in enumerate(content):
        for k in range(8):
            m = ms[i * 8 + k]
            np.testing.assert_array_equal(m.profile, power[k].astype(np.float32) / 255)
            assert m.t_s == pytest.approx((t[k] - stamps[0]) * 1e-6)
            az = enc[k] * 2 * math.pi / 5600
            assert math.cos(m.pan_rad) == pytest.approx(math.cos(az))
            assert math.sin(m.pan_rad) == pytest.approx(-math.sin(az))  # clockwise azimuth
    np.testing.assert_allclose(ms[0].range_m[:2], [0.5 * BIN_M, 1.5 * BIN_M], rtol=1e-6)
    gt = src.ground_truth_poses()
    # first scan is the origin; the next is 2 m ahead and turned 0.1 rad clockwise
    np.testing.assert_allclose(gt.as_array()[1, 1:], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(gt.as_array()[2, 1:], [2.0, 0.0, -0.1], atol=1e-12)
    x2 = 2.0 + 2.0 * math.cos(-0.1)
    np.testing.assert_allclose(gt.as_array()[3, 1:3], [x2, 2.0 * math.sin(-0.1)], atol=1e-12)


def test_without_ground_truth(tmp_path):
    d, _, _ = _tiny_dir(tmp_path, gt=False)
    src = OxfordRadarSource(d)
    assert src.ground_truth_poses() is None
    assert all(m.robot.x_m == 0 for m in src.measurements())


def test_bad_timestamps_line(tmp_path):
    d, _, _ = _tiny_dir(tmp_path)
    (d / "radar.timestamps").write_text("1000000 1\nnot-a-stamp 1\n")
    with pytest.raises(LogError, match=r"radar\.timestamps: line 2: timestamp 'not-a-stamp'"):
        OxfordRadarSource(d)


def test_missing_and_truncated_png(tmp_path):
    d, stamps, _ = _tiny_dir(tmp_path)
    png = d / "radar" / f"{stamps[1]}.png"
    data = png.read_bytes()
    png.write_bytes(data[: len(data) // 2])
    src = OxfordRadarSource(d)
    with pytest.raises(LogError, match=rf"{stamps[1]}\.png: cannot read polar radar PNG"):
        list(src.measurements())
    png.unlink()
    with pytest.raises(LogError, match=rf"{stamps[1]}\.png: listed in radar\.timestamps but missing"):
        OxfordRadarSource(d)


def test_broken_odometry_chain(tmp_path):
    d, _, _ = _tiny_dir(tmp_path)
    p = d / "gt" / "radar_odometry.csv"
    lines = p.read_text().splitlines()
    del lines[2]  # drop the second row: the third no longer continues the chain
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogError, match=r"radar_odometry\.csv: line \d: destination_radar_timestamp"):
        OxfordRadarSource(d)


# --- the real tiny drive ---------------------------------------------------------

@pytest.fixture(scope="module")
def oxford(request):
    from conftest import shared_data_path
    return OxfordRadarSource(shared_data_path("oxford-radar-tiny"))


def test_real_counts_and_times(oxford):
    assert oxford.metadata["n_scans"] == 11
    assert oxford.n_azimuths == 400 and oxford.n_bins == 3768
    ms = list(oxford.measurements())
    assert len(ms) == 11 * 400
    t = np.array([m.t_s for m in ms])
    assert np.all(np.diff(t) > 0)
    assert all(m.profile.shape == (3768,) and m.profile.dtype == np.float32 for m in ms[:5])
    assert 0 <= min(float(m.profile.min()) for m in ms) and max(float(m.profile.max()) for m in ms) <= 1


def test_real_poses_move_forward(oxford):
    gt = oxford.ground_truth_poses()
    step = np.hypot(np.diff(gt.x_m), np.diff(gt.y_m))
    assert np.all((step > 1.4) & (step < 2.7))
    assert np.all(np.diff(gt.x_m) > 1.4)  # forward along the car's initial heading
    assert np.all(np.abs(gt.theta_rad) < 0.2)


def _peaks_world(src, index, poses):
    """Range peaks of one scan placed in the world with the given per-azimuth poses."""
    from scipy.ndimage import maximum_filter1d

    t_us, az, valid, power = src.scan(index)
    p = power * 255
    m = (p >= 80) & (p == maximum_filter1d(p, 7, axis=1))
    m[:, : int(3 / BIN_M)] = False
    rows, bins = np.nonzero(m)
    r = (bins + 0.5) * BIN_M
    b = poses[rows, 2] - az[rows]
    return np.column_stack([poses[rows, 0] + r * np.cos(b), poses[rows, 1] + r * np.sin(b)])


def test_real_odometry_convention_overlaps_better_than_inverse(oxford):
    """Consecutive scans overlap better with the chosen convention than with
    the inverse one. Here all peaks count (≈0.26 m vs ≈0.88 m); the module
    docstring quotes the numbers for peaks within 60 m (0.209 m vs 0.63–0.72 m)."""
    from scipy.spatial import cKDTree

    gt = oxford.ground_truth_poses()
    pose = gt.as_array()[:, 1:]
    # the inverse convention: every step reversed (relative motion negated in the
    # previous pose's frame), chained the same way
    inv = [np.zeros(3)]
    for k in range(1, len(pose)):
        a, b = pose[k - 1], pose[k]
        c, s = math.cos(a[2]), math.sin(a[2])
        dx, dy = c * (b[0] - a[0]) + s * (b[1] - a[1]), -s * (b[0] - a[0]) + c * (b[1] - a[1])
        dth = b[2] - a[2]
        cc, ss = math.cos(-dth), math.sin(-dth)
        step = np.array([-(cc * dx - ss * dy), -(ss * dx + cc * dy), -dth])
        q = inv[-1]
        c2, s2 = math.cos(q[2]), math.sin(q[2])
        inv.append(np.array([q[0] + c2 * step[0] - s2 * step[1], q[1] + s2 * step[0] + c2 * step[1],
                             q[2] + step[2]]))
    inv = np.array(inv)
    t_us = (gt.t_s * 1e6).astype(np.int64) + oxford.t0_us

    def median_residual(poses_all):
        from radarmap.pose_interp import interpolate_poses

        pts = []
        for i in range(11):
            t_az = oxford.scan(i)[0]
            pts.append(_peaks_world(oxford, i, interpolate_poses(t_az, t_us, poses_all)))
        return float(np.mean([np.median(cKDTree(pts[i]).query(pts[i + 1])[0]) for i in range(10)]))

    chosen, inverse = median_residual(pose), median_residual(inv)
    print(f"median NN residual: chosen {chosen:.3f} m, inverse {inverse:.3f} m")
    assert chosen < 0.3
    assert inverse > 2 * chosen


def test_the_navtech_profile_model_is_declared_and_the_default_map_reads_it(oxford):
    # Navtech power is log-scaled (0.5 dB steps): read as an amplitude, its
    # noise floor looks like targets. The source says so, `radarmap map` takes
    # it for arc-carving, and a user's config still wins.
    import itertools

    from radarmap.mapping.carving import CarvingBackend
    from radarmap.measurement import Measurement
    from radarmap.pipeline.map import with_source_defaults
    from radarmap.sources.navtech import NAVTECH_PROFILE_MODEL

    assert oxford.metadata["profile_model"] == NAVTECH_PROFILE_MODEL
    assert with_source_defaults(oxford, "arc-carving", {})["profile_noise"] == "log-power"
    assert with_source_defaults(oxford, "arc-carving", {"profile_noise": "amplitude"})["profile_noise"] == "amplitude"
    assert with_source_defaults(oxford, "thesis", {}) == {}
    scan = [m for m in itertools.islice(oxford.measurements(), 400) if isinstance(m, Measurement)]
    profiles, range_m = np.stack([m.profile for m in scan]), np.asarray(scan[0].range_m)

    def far_detections(params):
        t = CarvingBackend(0.05, params).targets_profiles(range_m, profiles, None)
        return int((np.asarray(t["range_m"]) > 100.0).sum())

    # One scan: beyond 100 m there is little to see; the amplitude reading finds ten times as much there.
    assert 10 * far_detections(with_source_defaults(oxford, "arc-carving", {})) < far_detections({})
