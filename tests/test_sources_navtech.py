"""Boreas, MulRan and RADIATE readers on small synthetic sequences written in each
dataset's documented layout (see the module docstrings of radarmap.sources.boreas,
.mulran, .radiate for the sources of each layout).

Each sequence puts one reflector at a known world position; the reader must
give it back there (± one range bin and the azimuth step) from the dataset's
ground-truth pose, its range axis and its azimuth convention."""

import csv
import math
import warnings

import numpy as np
import pytest
from PIL import Image
from radarmap.errors import InputError, InputWarning, LogError
from radarmap.measurement import LaserScan, Measurement
from radarmap.sources import open_source
from radarmap.sources.boreas import BoreasRadarSource, rotation_enu_sensor
from radarmap.sources.mulran import MulranRadarSource
from radarmap.sources.oxford import load_polar_png
from radarmap.sources.radiate import EARTH_RADIUS_M, RadiateSource


def _peak_world(ms):
    """World position of the strongest bin over the measurements."""
    best = max((m for m in ms if isinstance(m, Measurement)), key=lambda m: float(m.profile.max()))
    i = int(np.argmax(best.profile))
    sx, sy = best.sensor_xy_m
    b = best.bearing_rad
    r = float(best.range_m[i])
    return np.array([sx + r * math.cos(b), sy + r * math.sin(b)]), best


# --- Boreas ----------------------------------------------------------------------

def _boreas_png(path, t_mid_us, n_az=16, n_bins=400, target=None):
    raw = np.zeros((n_az, 11 + n_bins), dtype=np.uint8)
    t = t_mid_us + (np.arange(n_az, dtype=np.int64) - (n_az // 2)) * 1000
    enc = (np.arange(n_az) * (5600 // n_az)).astype("<u2")
    raw[:, 0:8] = t.astype("<i8").view(np.uint8).reshape(n_az, 8)
    raw[:, 8:10] = enc.view(np.uint8).reshape(n_az, 2)
    raw[:, 11:] = 5
    if target is not None:
        k, b = target
        raw[k, 11 + b] = 250
    Image.fromarray(raw).save(path)
    return t, enc


def _boreas_dir(tmp_path, t0_us=1_606_417_230_000_000, poses=True, target=(3, 200)):
    d = tmp_path / "boreas-2020-11-26-13-58"
    (d / "radar").mkdir(parents=True)
    stamps = [t0_us + 250_000 * i for i in range(3)]
    for i, s in enumerate(stamps):
        _boreas_png(d / "radar" / f"{s}.png", s, target=target if i == 1 else None)
    # radar frame z down (roll π), heading 0.5 rad, driving 2 m per scan along it
    rows = []
    for i, s in enumerate(stamps):
        e, n = 623425.0 + 2.0 * i * math.cos(0.5), 4848820.0 + 2.0 * i * math.sin(0.5)
        rows.append([s, e, n, 154.0, 0, 0, 0, math.pi, 0.0, 0.5, 0, 0, 0])
    if poses:
        (d / "applanix").mkdir()
        with open(d / "applanix" / "radar_poses.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["GPSTime", "easting", "northing", "altitude", "vel_east", "vel_north", "vel_up",
                        "roll", "pitch", "heading", "angvel_z", "angvel_y", "angvel_x"])
            w.writerows(rows)
    return d, stamps, rows


def test_boreas_reflector_lands_in_enu(tmp_path):
    d, stamps, rows = _boreas_dir(tmp_path)
    src = open_source(d)
    assert isinstance(src, BoreasRadarSource)
    assert src.bin_m == 0.0596 and src.range_offset_m == -0.31
    ms = list(src.measurements())
    assert len(ms) == 3 * 16 == src.metadata["n_records"]
    assert src.range_m[0] > 0 and src.range_m[0] == pytest.approx(6 * 0.0596 - 0.31, abs=1e-6)
    # where the dataset's own convention puts bin 200 of azimuth 3 of scan 1:
    # p_enu = r_enu + C_enu_radar · (ρ cos a, ρ sin a, 0) with C from pyboreas' yawPitchRollToRot
    rho = 200 * 0.0596 - 0.31
    a = 3 * (5600 // 16) * 2 * math.pi / 5600
    c = rotation_enu_sensor(math.pi, 0.0, 0.5)
    expected = np.array(rows[1][1:3]) + (c @ [rho * math.cos(a), rho * math.sin(a), 0])[:2]
    expected -= np.array(rows[0][1:3])  # world origin = first pose
    got, best = _peak_world(ms)
    assert np.linalg.norm(got - expected) < 0.0596 + 1e-6
    assert best.t_s == pytest.approx((stamps[1] - 5000 - stamps[0]) * 1e-6)
    assert src.metadata["world_origin"] == {"easting_m": 623425.0, "northing_m": 4848820.0}
    gt = src.ground_truth_poses()
    np.testing.assert_allclose(gt.theta_rad, 0.5, atol=1e-12)
    np.testing.assert_allclose(gt.x_m[2], 4 * math.cos(0.5), atol=1e-9)


def test_boreas_resolution_after_upgrade(tmp_path):
    d, _, _ = _boreas_dir(tmp_path, t0_us=1_640_000_000_000_000)
    assert BoreasRadarSource(d).bin_m == 0.04381


def test_boreas_without_poses_says_so(tmp_path):
    d, _, _ = _boreas_dir(tmp_path, poses=False)
    assert not BoreasRadarSource.can_open(d)  # no applanix/: not sniffed
    with pytest.raises(LogError, match=r"no usable poses .*radar_poses\.csv is missing.*poses='none'"):
        open_source(d, kind="boreas-radar")
    src = open_source(d, kind="boreas-radar", poses="none")
    assert src.metadata["poses"] == "none" and src.ground_truth_poses() is None
    assert src.metadata["frame"].startswith("sensor")
    ms = list(src.measurements())
    assert all(m.robot.x_m == 0 and m.robot.theta_rad == 0 for m in ms)
    got, best = _peak_world(ms)  # sensor frame: clockwise azimuth → pan −a
    assert best.pan_rad == pytest.approx(-3 * (5600 // 16) * 2 * math.pi / 5600)
    with pytest.raises(InputError, match="poses: 'odometry' is invalid"):
        BoreasRadarSource(d, poses="odometry")


def test_boreas_bad_pose_line(tmp_path):
    d, _, _ = _boreas_dir(tmp_path)
    p = d / "applanix" / "radar_poses.csv"
    lines = p.read_text().splitlines()
    f = lines[2].split(",")
    lines[2] = ",".join(f[:1] + ["east"] + f[2:])
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogError, match=r"radar_poses\.csv: line 3: non-numeric field"):
        BoreasRadarSource(d)


def test_boreas_scan_outside_poses_is_skipped(tmp_path):
    d, stamps, _ = _boreas_dir(tmp_path)
    late = stamps[-1] + 5_000_000
    _boreas_png(d / "radar" / f"{late}.png", late)
    src = BoreasRadarSource(d)
    with pytest.warns(InputWarning, match="1 of 4 scans lie more than 0.5 s outside"):
        ms = list(src.measurements())
    assert len(ms) == 3 * 16 and src.metadata["scans_without_pose"] == 1


def test_boreas_from_oxford_sample(tmp_path):
    """An Oxford scan re-filed as a Boreas one (same 11 metadata columns) reads the same power."""
    from conftest import shared_data_path

    ox = shared_data_path("oxford-radar-tiny")
    png = sorted((ox / "radar").glob("*.png"))[0]
    t_us, _, _, power = load_polar_png(png)
    d = tmp_path / "boreas-from-oxford"
    (d / "radar").mkdir(parents=True)
    mid = int(t_us[len(t_us) // 2])
    (d / "radar" / f"{mid}.png").write_bytes(png.read_bytes())
    src = BoreasRadarSource(d, poses="none")
    t_ns, az, p, sense = src.scan(0)
    np.testing.assert_array_equal(p, power[:, src.metadata["first_bin"]:])
    np.testing.assert_array_equal(t_ns, t_us * 1000)
    assert sense == -1


# --- MulRan ----------------------------------------------------------------------

def _T(x, y, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0.3], [0, 0, 0, 1.0]])


def _mulran_dir(tmp_path, target=(57, 300), poses=True, n_bins=3360):
    d = tmp_path / "KAIST01"
    polar = d / "sensor_data" / "radar" / "polar"
    polar.mkdir(parents=True)
    stamps = [1_561_000_000_000_000_000 + 250_000_000 * i for i in range(3)]
    for i, s in enumerate(stamps):
        img = np.full((n_bins, 400), 3, dtype=np.uint8)  # rows = range, columns = azimuth
        if i == 1:
            img[target[1], target[0]] = 240
        Image.fromarray(img).save(polar / f"{s}.png")
    T = [_T(353000.0 + 3.0 * i, 4026000.0 + 1.0 * i, 0.2 + 0.05 * i) for i in range(3)]
    if poses:
        with open(d / "global_pose.csv", "w") as f:
            for s, t in zip([stamps[0] - 300_000_000] + stamps[1:] + [stamps[-1] + 300_000_000], T + [T[-1]]):
                f.write(",".join([str(s)] + [str(float(v)) for v in t[:3].reshape(-1)]) + "\n")
    return d, stamps, T


def test_mulran_reflector_lands_in_world(tmp_path):
    d, stamps, T = _mulran_dir(tmp_path)
    src = open_source(d)
    assert isinstance(src, MulranRadarSource)
    assert src.metadata["n_bins"] == 3360 and src.metadata["n_azimuths_per_scan"] == 400
    ms = list(src.measurements())
    got, best = _peak_world(ms)
    # radar at T_world_base · T_base_radar; a clockwise Navtech azimuth a is (ρ cos a, −ρ sin a) there
    rho, a = (300 + 0.5) * 0.0596, 57 * 2 * math.pi / 400
    yaw_r = math.radians(0.9)
    t_base_radar = np.array([[math.cos(yaw_r), -math.sin(yaw_r), 0, 1.50],
                             [math.sin(yaw_r), math.cos(yaw_r), 0, -0.04], [0, 0, 1, 1.97], [0, 0, 0, 1]])
    # the azimuth's time (end stamp − period + (j+0.5)/400·period) falls between poses 0 and 1
    t_az = stamps[1] - 250_000_000 + int((57.5 / 400) * 250_000_000)
    assert best.t_s == pytest.approx((t_az - (stamps[0] - 250_000_000)) * 1e-9)
    t_poses = [stamps[0] - 300_000_000, stamps[1]]
    w = (t_az - t_poses[0]) / (t_poses[1] - t_poses[0])
    x = (1 - w) * T[0][0, 3] + w * T[1][0, 3]
    y = (1 - w) * T[0][1, 3] + w * T[1][1, 3]
    yaw = 0.2 + 0.05 * w
    T_w = _T(x, y, yaw) @ t_base_radar
    expected = (T_w @ [rho * math.cos(a), -rho * math.sin(a), 0, 1])[:2] - T[0][:2, 3]
    assert np.linalg.norm(got - expected) < 0.0596 + 1e-6
    assert src.metadata["world_origin"]["x_m"] == 353000.0


def test_mulran_bad_pose_line_and_missing_poses(tmp_path):
    d, _, _ = _mulran_dir(tmp_path)
    p = d / "global_pose.csv"
    lines = p.read_text().splitlines()
    lines[1] = ",".join(lines[1].split(",")[:9])
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogError, match=r"global_pose\.csv: line 2: 9 fields, expected 13"):
        MulranRadarSource(d)
    p.unlink()
    with pytest.raises(LogError, match=r"no usable poses .*global_pose\.csv is missing"):
        MulranRadarSource(d)
    assert MulranRadarSource(d, poses="none").metadata["poses"] == "none"


def test_mulran_image_without_an_azimuth_axis(tmp_path):
    d, stamps, _ = _mulran_dir(tmp_path, n_bins=400)
    with pytest.raises(LogError, match=r"image shape \(400, 400\), expected 3360 range rows"):
        MulranRadarSource(d)


def test_mulran_from_oxford_sample(tmp_path):
    """An Oxford scan's power, re-encoded as a MulRan range × azimuth image, reads back."""
    from conftest import shared_data_path

    png = sorted((shared_data_path("oxford-radar-tiny") / "radar").glob("*.png"))[0]
    power = (load_polar_png(png)[3] * 255).round().astype(np.uint8)[:, :3360]
    d = tmp_path / "mulran-from-oxford"
    polar = d / "sensor_data" / "radar" / "polar"
    polar.mkdir(parents=True)
    Image.fromarray(np.ascontiguousarray(power.T)).save(polar / "1561000000000000000.png")
    src = open_source(d, poses="none")
    np.testing.assert_array_equal(src.scan(0)[2], power.astype(np.float32) / 255)


# --- RADIATE ---------------------------------------------------------------------

def _gps_file(path, lat, lon, v_north, v_east):
    lines = [f"{lat:.15f},{lon:.15f},209.2"] + ["0,0,0"] * 3 + ["-0.004,0.006,-0.986,-0.165"] + \
        ["0,0,0"] * 11 + [f"{v_north:.5f},{v_east:.5f},0.0", "0,0,0"]
    path.write_text(" \n".join(lines) + " \n")


def _radiate_dir(tmp_path, target=(120, 70), gps=True, lidar=True):
    d = tmp_path / "city_3_7"
    (d / "Navtech_Polar").mkdir(parents=True)
    t0 = 1574859771.744660272
    times = ["1574859771.744660272", "1574859771.994660272", "1574859772.244660272"]
    with open(d / "Navtech_Polar.txt", "w") as f:
        for i, t in enumerate(times):
            f.write(f"Frame: {i + 1:06d} Time: {t}\n")
            img = np.full((576, 400), 2, dtype=np.uint8)  # rows = range, columns = azimuth
            if i == 1:
                img[target[1], target[0]] = 230
            Image.fromarray(img).save(d / "Navtech_Polar" / f"{i + 1:06d}.png")
    lat0, lon0 = 55.892359288186391, -3.321673745285121
    heading = math.radians(-143.5)  # ENU, counter-clockwise from east; 10 m/s along it
    if gps:
        (d / "GPS_IMU_Twist").mkdir()
        with open(d / "GPS_IMU_Twist.txt", "w") as f:
            for k in range(12):
                t = t0 - 0.2 + 0.1 * k
                f.write(f"Frame: {k + 1:06d} Time: {t:.9f}\n")
                dist = 10.0 * (t - t0)
                de, dn = dist * math.cos(heading), dist * math.sin(heading)
                lat = lat0 + math.degrees(dn / EARTH_RADIUS_M)
                lon = lon0 + math.degrees(de / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))
                _gps_file(d / "GPS_IMU_Twist" / f"{k + 1:06d}.txt", lat, lon,
                          10 * math.sin(heading), 10 * math.cos(heading))
    if lidar:
        (d / "velo_lidar").mkdir()
        with open(d / "velo_lidar.txt", "w") as f:
            for k, t in enumerate([t0 - 1.0, t0 + 0.1, t0 + 0.3]):
                f.write(f"Frame: {k + 1:06d} Time: {t:.9f}\n")
                pts = [[10.0, 0.0, 0.2, 50, 16], [10.0, 0.0, -3.0, 50, 1], [0.0, -5.0, 0.0, 30, 20]]
                with open(d / "velo_lidar" / f"{k + 1:06d}.csv", "w") as g:
                    g.writelines(",".join(str(v) for v in p) + "\n" for p in pts)
    return d, t0, heading


def test_radiate_reflector_lands_in_world(tmp_path):
    d, t0, heading = _radiate_dir(tmp_path)
    src = open_source(d)
    assert isinstance(src, RadiateSource)
    assert src.metadata["n_bins"] == 576 and src.metadata["n_azimuths_per_scan"] == 400
    assert float(src.range_m[1]) == pytest.approx(0.173611)
    recs = list(src.measurements())
    t = [r.t_s for r in recs]
    assert t == sorted(t)
    scans = [r for r in recs if isinstance(r, LaserScan)]
    assert len(scans) == 2  # the frame a second before the radar is left out
    got, best = _peak_world(recs)
    t_scan = 1574859771.994660272 - t0
    t_az = t_scan + (120.5 / 400) * 0.25
    assert best.t_s == pytest.approx(t_az, abs=1e-6)
    # world origin = the first GPS fix, 0.2 s (2 m) before t0
    pos = 10.0 * (t_az + 0.2) * np.array([math.cos(heading), math.sin(heading)])
    rho, a = 70 * 0.173611, 120 * 2 * math.pi / 400
    b = heading - a  # clockwise azimuth from the radar's forward axis
    expected = pos + rho * np.array([math.cos(b), math.sin(b)])
    assert np.linalg.norm(got - expected) < 0.1736 + 1e-3
    assert src.metadata["pose_source"].startswith("GPS")
    np.testing.assert_allclose(src.ground_truth_poses().theta_rad, heading, atol=1e-9)


def test_radiate_lidar_scan(tmp_path):
    d, t0, heading = _radiate_dir(tmp_path)
    src = RadiateSource(d, poses="none")
    scan = next(src.laser_scans())
    assert scan.robot.x_m == pytest.approx(0.6003) and scan.robot.y_m == pytest.approx(-0.120102)
    ang = scan.angle_min_rad + np.arange(len(scan.ranges_m)) * scan.angle_increment_rad
    hit = scan.ranges_m < scan.max_range_m
    assert hit.sum() == 2  # the point 3 m below the lidar is outside the height band
    np.testing.assert_allclose(sorted(scan.ranges_m[hit]), [5.0, 10.0], atol=1e-5)
    np.testing.assert_allclose(sorted(np.abs(ang[hit])), [0.5 * scan.angle_increment_rad, math.pi / 2],
                               atol=scan.angle_increment_rad)


def test_radiate_bad_lines(tmp_path):
    d, _, _ = _radiate_dir(tmp_path)
    (d / "Navtech_Polar.txt").write_text("Frame: 000001 Time: 1574859771.744660272\nFrame 2 at noon\n")
    with pytest.raises(LogError, match=r"Navtech_Polar\.txt: line 2: 'Frame 2 at noon'; expected 'Frame: <N>"):
        RadiateSource(d)
    d2, _, _ = _radiate_dir(tmp_path / "b")
    g = d2 / "GPS_IMU_Twist" / "000003.txt"
    g.write_text(g.read_text().replace("55.89", "north", 1))
    with pytest.raises(LogError, match=r"000003\.txt: line 1: .*expected comma-separated numbers"):
        RadiateSource(d2)


def test_radiate_without_gps_says_so(tmp_path):
    d, _, _ = _radiate_dir(tmp_path, gps=False, lidar=False)
    with pytest.raises(LogError, match=r"no usable poses .*GPS_IMU_Twist\.txt is missing.*--poses none"):
        open_source(d)
    src = open_source(d, poses="none")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ms = list(src.measurements())
    assert len(ms) == 3 * 400 and all(m.robot.x_m == 0 for m in ms)
    assert src.metadata["ground_truth"] is False


def test_sniffing_picks_each_reader(tmp_path):
    from radarmap.sources import OxfordRadarSource

    b, _, _ = _boreas_dir(tmp_path / "b")
    m, _, _ = _mulran_dir(tmp_path / "m")
    r, _, _ = _radiate_dir(tmp_path / "r")
    assert type(open_source(b)) is BoreasRadarSource
    assert type(open_source(m)) is MulranRadarSource
    assert type(open_source(r)) is RadiateSource
    # an Oxford directory (radar.timestamps) is never taken for Boreas
    (b / "radar.timestamps").write_text("")
    assert not BoreasRadarSource.can_open(b)
    assert OxfordRadarSource.can_open(b)


def test_cli_maps_a_sequence_without_poses_in_the_sensor_frame(tmp_path):
    """`radarmap map SEQ --poses none`: a MulRan sequence without global_pose.csv maps (scans at the sensor
    origin) instead of stopping; without the flag the error names it; a source with its own poses refuses it."""
    import subprocess
    import sys

    seq, _stamps, _T_world = _mulran_dir(tmp_path, poses=False, n_bins=600)  # 36 m: a small map

    def run(*args):
        return subprocess.run([sys.executable, "-m", "radarmap.cli", "map", str(seq), *args],
                              capture_output=True, text=True, timeout=300)

    refused = run("-o", str(tmp_path / "m0"), "--quiet")
    assert refused.returncode == 2 and "--poses none" in refused.stderr, refused.stderr
    done = run("-o", str(tmp_path / "m1"), "--poses", "none", "--kind", "mulran-radar", "--quiet")
    assert done.returncode == 0, done.stderr
    import numpy as np

    with np.load(tmp_path / "m1" / "map.npz") as z:
        assert z["layer_known"].any()  # the scans were integrated ...
        assert np.abs(z["overlay_trajectory_xy_m"]).max() < 1e-9  # ... all from the sensor's origin
    wrong = run("-o", str(tmp_path / "m2"), "--poses", "none", "--kind", "boreas-radar", "--quiet")
    assert wrong.returncode == 2 and "error" in wrong.stderr
