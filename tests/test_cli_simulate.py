"""`radarmap simulate`: a built-in scene to an MCAP log; bad scenes fail in one line."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

sim = pytest.importorskip("radarmap.sim")

from radarmap.measurement import LaserScan, Measurement  # noqa: E402
from radarmap.recording import topics as T  # noqa: E402
from radarmap.sources.mcap import McapSource  # noqa: E402

RADARMAP = Path(sys.executable).with_name("radarmap")


def run(*args):
    cmd = [str(RADARMAP)] if RADARMAP.exists() else [sys.executable, "-m", "radarmap.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=600)


def test_simulate_builtin_scene_to_mcap_and_read_back(tmp_path):
    out = tmp_path / "run.mcap"
    r = run("simulate", "indoor", "-o", str(out), "--duration", "2", "--seed", "4")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.strip().splitlines()) == 1 and "measurements" in r.stdout
    assert out.is_file() and not (tmp_path / "run.mcap.partial").exists()
    with open(out, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        topics = {ch.topic for _, ch, _ in reader.iter_messages()}
    assert {T.PROFILE, T.RAW, T.POSE, T.TF, T.CONFIG, T.RUN_INFO} <= topics
    src = McapSource(out)
    assert src.complete and src.run_info.source == "simulate" and src.run_info.seed == 4
    back = list(src.measurements())
    # Same records as running the simulator directly.
    s = sim.Simulator(sim.builtin_scene("indoor"), seed=4)
    direct = list(s.run(2.0))
    meas = [m for m in back if isinstance(m, Measurement)]
    assert len(meas) == sum(isinstance(m, Measurement) for m in direct) > 0
    for a, b in zip([m for m in direct if isinstance(m, Measurement)], meas):
        assert a.seq == b.seq and a.t_s == b.t_s and a.robot == b.robot and a.pan_rad == b.pan_rad
        np.testing.assert_array_equal(a.raw_if, b.raw_if)
        np.testing.assert_array_equal(np.asarray(a.profile, np.float32), b.profile)
        np.testing.assert_array_equal(a.range_m, b.range_m)
    scans = [m for m in back if isinstance(m, LaserScan)]
    assert len(scans) == sum(isinstance(m, LaserScan) for m in direct)
    for a, b in zip([m for m in direct if isinstance(m, LaserScan)], scans):
        assert a.t_s == b.t_s and a.robot == b.robot
        np.testing.assert_array_equal(np.asarray(a.ranges_m, np.float64), b.ranges_m)


def test_no_raw_option(tmp_path):
    out = tmp_path / "run.mcap"
    r = run("simulate", "indoor", "-o", str(out), "--duration", "0.5", "--no-raw")
    assert r.returncode == 0, r.stderr
    assert T.RAW not in McapSource(out).topics()


def test_bad_scene_is_one_line_exit_2_and_no_output(tmp_path):
    scene = tmp_path / "bad.yaml"
    scene.write_text("name: bad\nwalls:\n  - {material: unobtainium, points: [[0, 0], [1, 0]]}\n")
    out = tmp_path / "run.mcap"
    r = run("simulate", str(scene), "-o", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("radarmap: error: ") and "walls[0].material" in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists() and not (tmp_path / "run.mcap.partial").exists()


def test_bad_config_override_names_the_field(tmp_path):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("slope: 0\n")
    r = run("simulate", "indoor", "-o", str(tmp_path / "x.mcap"), "--config", str(cfg))
    assert r.returncode == 2 and "slope" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.mcap").exists()
