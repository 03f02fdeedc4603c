import gzip
import math

import numpy as np
import pytest
from radarmap.errors import InputWarning, LogError
from radarmap.measurement import LaserScan
from radarmap.sources import CarmenSource, open_source


def _flaser(ranges, pose, odom, t):
    vals = " ".join(f"{r:g}" for r in ranges)
    return (f"FLASER {len(ranges)} {vals} {pose[0]} {pose[1]} {pose[2]} "
            f"{odom[0]} {odom[1]} {odom[2]} {t} host {t}\n")


def _tiny_log(path, *, gz=False):
    lines = [
        "# message formats defined: PARAM SYNC ODOM FLASER\n",
        "PARAM robot_frontlaser_offset 0.0 nohost 0\n",
        "ODOM 0 0 0 0 0 0 0.5 host 0.5\n",
        _flaser([1.0, 2.0, 3.0, 50.0], (1.0, 2.0, 0.5), (1.1, 2.1, 0.6), 1.0),
        "NEFF 15\n",
        "ODOM 0.2 0.1 0.05 0.3 0 0 1.5 host 1.5\n",
        _flaser([4.0, 50.0, 2.5, 1.5], (1.5, 2.0, 0.7), (1.6, 2.1, 0.8), 2.0),
        "ROBOTLASER1 0 -1.5708 3.14159 1.5708 8.0 0.01 0 3 1 2 8.0 0 "
        "3 4 0.1 5 6 0.2 0 0 0 0 0 3.0 host 3.0\n",
    ]
    text = "".join(lines)
    if gz:
        with gzip.open(path, "wt") as f:
            f.write(text)
    else:
        path.write_text(text)
    return path


@pytest.mark.parametrize("gz", [False, True])
def test_tiny_log_round_trip(tmp_path, gz):
    path = _tiny_log(tmp_path / ("tiny-corrected.log.gz" if gz else "tiny-corrected.log"), gz=gz)
    src = open_source(path)
    assert isinstance(src, CarmenSource)
    recs = list(src.measurements())
    assert all(isinstance(r, LaserScan) for r in recs)
    assert [r.t_s for r in recs] == [1.0, 2.0, 3.0]
    a, b, c = recs
    np.testing.assert_array_equal(a.ranges_m, [1.0, 2.0, 3.0, 50.0])
    assert (a.robot.x_m, a.robot.y_m, a.robot.theta_rad) == (1.0, 2.0, 0.5)
    assert a.extra["odom"].theta_rad == 0.6
    assert a.max_range_m == 50.0  # the largest FLASER reading = "no return"
    assert a.angle_min_rad == pytest.approx(-math.pi / 2)
    assert a.angle_min_rad + 3 * a.angle_increment_rad == pytest.approx(math.pi / 2)
    # ROBOTLASER1 carries its own max range and the laser pose
    assert c.max_range_m == 8.0 and c.extra["message"] == "ROBOTLASER1"
    assert (c.robot.x_m, c.robot.y_m) == (3.0, 4.0)
    assert c.extra["odom"].x_m == 5.0
    tr = src.trajectory()
    np.testing.assert_array_equal(tr.x_m, [1.0, 1.5, 3.0])
    assert src.ground_truth_poses() is not None
    od = src.odometry()
    np.testing.assert_array_equal(od.x_m, [0.0, 0.2])
    assert src.metadata["n_records"] == 3 and src.metadata["kind"] == "carmen"


def test_max_range_option_and_uncorrected(tmp_path):
    path = _tiny_log(tmp_path / "raw.log")
    src = CarmenSource(path, max_range_m=40.0)
    assert next(src.measurements()).max_range_m == 40.0
    assert src.ground_truth_poses() is None


@pytest.mark.parametrize(
    "bad_line, what",
    [
        ("FLASER 4 1 2 3\n", "truncated"),
        ("FLASER 4 1 2 x 4 0 0 0 0 0 0 5.0 host 5.0\n", "'x' is not a number"),
        ("FLASER four 1 2\n", "not an integer"),
        ("ODOM 1 2 3\n", "truncated"),
        ("garbage-line 1 2\n", "unrecognised record"),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, bad_line, what):
    path = _tiny_log(tmp_path / "bad.log")
    text = path.read_text().splitlines(keepends=True)
    text.insert(4, bad_line)
    path.write_text("".join(text))
    with pytest.raises(LogError) as err:
        CarmenSource(path)
    msg = str(err.value)
    assert str(path) in msg and "line 5" in msg and what in msg
    assert "\n" not in msg


def test_truncated_gzip(tmp_path):
    good = _tiny_log(tmp_path / "t.log.gz", gz=True)
    data = good.read_bytes()
    cut = tmp_path / "cut.log.gz"
    cut.write_bytes(data[: len(data) // 2])
    # What the stream held before the cut is used, said once; with nothing before it the log is refused.
    import warnings

    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        try:
            src = CarmenSource(cut)
        except LogError as exc:
            src = None
            assert "file is truncated or corrupt" in str(exc)
    if src is not None:
        assert [str(w.message) for w in said if issubclass(w.category, InputWarning)] and \
            "the compressed stream ends after line" in str(said[0].message)
        whole = list(CarmenSource(good).measurements())
        part = list(src.measurements())
        assert 0 < len(part) <= len(whole)
        assert all(np.array_equal(a.ranges_m, b.ranges_m) for a, b in zip(part, whole))
    empty = tmp_path / "empty.log.gz"
    empty.write_bytes(data[:12])
    with pytest.raises(LogError, match=r"empty\.log\.gz: after line \d+: file is truncated"):
        CarmenSource(empty)


def test_empty_log(tmp_path):
    p = tmp_path / "empty.log"
    p.write_text("# nothing\n")
    with pytest.raises(LogError, match="no FLASER"):
        CarmenSource(p)


@pytest.mark.parametrize("name, n", [("intel-corrected.log.gz", 910), ("aces-corrected.log.gz", 440)])
def test_real_logs(shared_data, name, n):
    src = open_source(shared_data("carmen", name))
    scans = list(src.measurements())
    assert len(scans) == n == src.metadata["n_scans"]
    assert all(len(s.ranges_m) == 180 for s in scans)
    tr = src.ground_truth_poses()
    assert len(tr) == n
    assert np.all(np.isfinite(tr.as_array()))
    assert np.all(np.diff(tr.t_s) >= 0)
    # the robot moves through a building: tens of metres, not a point
    assert np.ptp(tr.x_m) > 10 and np.ptp(tr.y_m) > 10
