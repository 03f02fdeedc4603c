"""Broken CARMEN logs, built from a good one: stamps all alike, stamps rounded to 10 s, a stamp going
backwards, a log with only odometry, a last line cut off mid-write, a gzip stream that ends early."""

from __future__ import annotations

import gzip
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from radarmap.errors import InputWarning, LogError
from radarmap.sources.carmen import CarmenSource
from radarmap.sources.timebase import DEFAULT_SPEED_M_PER_S, MIN_SCAN_PERIOD_S, check_stamps, recover_times

INTEL = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "carmen" / "intel-corrected.log.gz"


def _good_lines(n_flaser: int = 120) -> list[str]:
    """The head of a real log (intel), or a synthetic one of the same layout where the data is absent."""
    if INTEL.is_file():
        out, k = [], 0
        with gzip.open(INTEL, "rt") as f:
            for line in f:
                out.append(line.rstrip("\n"))
                k += line.startswith("FLASER")
                if k == n_flaser:
                    return out
    rng = np.random.default_rng(3)
    out = []
    for i in range(n_flaser):
        t = 0.2 * i
        x, y, th = 0.05 * i, 0.01 * i, 0.002 * i
        out.append(f"ODOM {x:.4f} {y:.4f} {th:.4f} 0.25 0 0 {t - 0.1:.6f} host {t - 0.1:.6f}")
        ranges = " ".join(f"{r:.2f}" for r in rng.uniform(1, 8, 180))
        out.append(f"FLASER 180 {ranges} {x:.4f} {y:.4f} {th:.4f} {x:.4f} {y:.4f} {th:.4f} {t:.6f} host {t:.6f}")
    return out


def _with_stamps(lines: list[str], stamp) -> list[str]:
    """Replaces the ipc and logger stamps of every record by stamp(old)."""
    out = []
    for line in lines:
        tok = line.split()
        if tok and tok[0] in ("FLASER", "ODOM"):
            t = stamp(float(tok[-3]))
            tok[-3], tok[-1] = f"{t:.6f}", f"{t:.6f}"
        out.append(" ".join(tok))
    return out


def _write(tmp_path: Path, lines: list[str], name: str = "drive.log", tail: str = "\n") -> Path:
    p = tmp_path / name
    p.write_text("\n".join(lines) + tail)
    return p


def _open(path: Path, **kw) -> tuple[CarmenSource, list[warnings.WarningMessage]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        src = CarmenSource(path, **kw)
    return src, [w for w in caught if issubclass(w.category, InputWarning)]


def test_good_log_keeps_its_stamps_and_says_nothing(tmp_path):
    lines = _good_lines()
    src, said = _open(_write(tmp_path, lines))
    assert said == []
    assert src.metadata["timebase"]["recovered"] is False
    stamps = [float(t.split()[-3]) for t in lines if t.startswith("FLASER")]
    traj = src.trajectory()
    assert np.allclose(traj.t_s + src.t0_s, stamps)


@pytest.mark.parametrize("stamp", [lambda t: 1234.5, lambda t: 10.0 * round(t / 10.0)], ids=["constant", "10s"])
def test_broken_stamps_are_recovered_from_the_path(tmp_path, stamp):
    good = _good_lines()
    src, said = _open(_write(tmp_path, _with_stamps(good, stamp)))
    assert len(said) == 1, [str(w.message) for w in said]
    msg = str(said[0].message)
    assert "120 scans carry" in msg and "distinct time stamps" in msg and "0.5 m/s" in msg
    tb = src.metadata["timebase"]
    assert tb["recovered"] is True and tb["n_scans"] == 120 and tb["n_distinct"] < 60
    traj = src.trajectory()
    # every scan kept, in log order, strictly forward in time
    assert len(traj) == 120
    assert np.all(np.diff(traj.t_s) > 0)
    good_xy = [(float(t.split()[-9]), float(t.split()[-8])) for t in good if t.startswith("FLASER")]
    assert np.allclose(np.column_stack([traj.x_m, traj.y_m]), good_xy)
    # spacing: the path at the nominal speed, never less than the shortest scan period
    step_m = np.hypot(np.diff(traj.x_m), np.diff(traj.y_m))
    dt = np.diff(traj.t_s)
    assert np.all(dt >= MIN_SCAN_PERIOD_S - 1e-12)
    assert np.all(dt >= step_m / DEFAULT_SPEED_M_PER_S - 1e-9)
    # odometry re-stamped into the same time base, inside the scans' span
    odom = src.odometry()
    assert len(odom) > 0 and np.all(np.diff(odom.t_s) >= 0)
    assert odom.t_s.min() >= traj.t_s.min() - 1e-9 and odom.t_s.max() <= traj.t_s.max() + 1e-9


def test_scan_period_option_spaces_scans_evenly(tmp_path):
    src, _ = _open(_write(tmp_path, _with_stamps(_good_lines(), lambda t: 7.0)), scan_period_s=0.25)
    assert np.allclose(np.diff(src.trajectory().t_s), 0.25)
    assert "0.25 s" in src.metadata["timebase"]["method"]


@pytest.mark.parametrize("kw, field", [({"speed_m_per_s": 0.0}, "speed"), ({"scan_period_s": -1.0}, "scan-period")])
def test_bad_recovery_options_name_the_field(tmp_path, kw, field):
    path = _write(tmp_path, _with_stamps(_good_lines(), lambda t: 7.0))
    with pytest.raises(Exception, match=field):
        CarmenSource(path, **kw)


def test_a_stamp_going_backwards_is_named_and_ordered(tmp_path):
    lines = _good_lines()
    idx = [i for i, t in enumerate(lines) if t.startswith("FLASER")][60]
    tok = lines[idx].split()
    tok[-3] = tok[-1] = f"{float(tok[-3]) - 5.0:.6f}"
    lines[idx] = " ".join(tok)
    src, said = _open(_write(tmp_path, lines))
    assert len(said) == 1 and f"line {idx + 1}: time goes back" in str(said[0].message)
    assert np.all(np.diff(src.trajectory().t_s) >= 0)
    assert src.metadata["timebase"]["recovered"] is False  # one glitch is not a broken clock


def test_log_with_odometry_only_is_refused_clearly(tmp_path):
    path = _write(tmp_path, [t for t in _good_lines() if t.startswith("ODOM")])
    with pytest.raises(LogError, match="no FLASER, RLASER or ROBOTLASER1 lines"):
        CarmenSource(path)


def test_truncated_last_line_is_dropped_with_a_warning(tmp_path):
    lines = _good_lines()
    last = max(i for i, t in enumerate(lines) if t.startswith("FLASER"))
    cut = lines[: last + 1]
    cut[-1] = cut[-1][: len(cut[-1]) // 2]
    src, said = _open(_write(tmp_path, cut, tail=""))
    assert len(said) == 1 and f"line {last + 1}" in str(said[0].message) and "dropped" in str(said[0].message)
    assert len(src.trajectory()) == 119


def test_bad_line_inside_the_log_is_still_an_error(tmp_path):
    lines = _good_lines()
    i = [k for k, t in enumerate(lines) if t.startswith("FLASER")][10]
    lines[i] = lines[i][:40]
    with pytest.raises(LogError, match=f"line {i + 1}:"):
        CarmenSource(_write(tmp_path, lines))


def test_gzip_cut_off_mid_stream_keeps_what_came_before(tmp_path):
    data = gzip.compress(("\n".join(_good_lines()) + "\n").encode())
    p = tmp_path / "drive.log.gz"
    p.write_bytes(data[: int(len(data) * 0.6)])
    src, said = _open(p)
    assert len(said) == 1 and "compressed stream ends" in str(said[0].message)
    assert 10 < len(src.trajectory()) < 120


def test_check_and_recover_on_plain_numbers():
    c = check_stamps(np.array([0.0, 0.0, 10.0, 10.0, 10.0, 20.0]))
    assert (c.n_distinct, c.n_repeated, c.n_backwards, c.resolution_s, c.broken) == (3, 3, 0, 10.0, True)
    assert not check_stamps(np.arange(100) * 0.1).broken
    t, _ = recover_times(np.array([[0, 0], [1, 0], [1, 0], [1, 0]]), np.array([0, 0, 0, math.pi / 2]))
    # 1 m at 0.5 m/s; at rest: the shortest period; a quarter turn at 30°/s
    assert np.allclose(np.diff(t), [2.0, MIN_SCAN_PERIOD_S, 3.0])


def test_broken_log_simulates_along_its_path_with_one_warning(tmp_path):
    """The whole command line: `radarmap simulate` of a log whose scans all share one stamp drives the radar
    along the logged path (not through one spot) and says so once."""
    import subprocess
    import sys

    from radarmap.measurement import Measurement
    from radarmap.sources import open_source

    log = _write(tmp_path, _with_stamps(_good_lines(), lambda t: 1234567000.0), name="broken.log")
    out = tmp_path / "sim.mcap"
    done = subprocess.run([sys.executable, "-m", "radarmap.cli", "simulate", str(log), "-o", str(out),
                           "--duration", "6", "--no-raw"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    warned = [ln for ln in done.stderr.splitlines() if "broken time stamps" in ln]
    assert len(warned) == 1 and warned[0].startswith("radarmap: warning:"), done.stderr
    meas = [r for r in open_source(out).measurements() if isinstance(r, Measurement)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InputWarning)
        path = CarmenSource(log).trajectory()  # the recovered time base
    t = np.array([m.t_s for m in meas])
    xy = np.array([(m.robot.x_m, m.robot.y_m) for m in meas])
    assert np.ptp(xy, axis=0).max() > 0.1  # not one spot
    # each measurement sits where the logged path is at that recovered time
    want = np.column_stack([np.interp(t, path.t_s, path.x_m), np.interp(t, path.t_s, path.y_m)])
    assert np.abs(xy - want).max() < 0.05


def test_truth_of_a_broken_log_warns_once_and_keeps_every_pose(tmp_path):
    """`radarmap truth` opens its log in several places (lidar map, scene, trajectory): still one warning."""
    import subprocess
    import sys

    log = _write(tmp_path, _with_stamps(_good_lines(), lambda t: 1234567000.0), name="broken.log")
    done = subprocess.run([sys.executable, "-m", "radarmap.cli", "truth", str(log), "-o", str(tmp_path / "truth")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert sum("broken time stamps" in ln for ln in done.stderr.splitlines()) == 1, done.stderr
    rows = (tmp_path / "truth" / "trajectory.csv").read_text().splitlines()[1:]
    assert len(rows) == 120  # every scan's pose, not one
    import yaml

    description = yaml.safe_load((tmp_path / "truth" / "scene.yaml").read_text())["description"]
    assert "time base recovered: path at 0.5 m/s" in description
