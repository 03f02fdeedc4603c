"""Rerun logging: an .rrd written by `radarmap map --rerun-save` reads back with
the Rerun SDK and holds the profile, map, pose, laser and beam entities."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from recording_helpers import synthetic_records  # noqa: E402

pytest.importorskip("rerun")

from radarmap.recording import record_measurements  # noqa: E402
from radarmap.sinks.rerun_sink import ENTITIES, rrd_entities  # noqa: E402
from radarmap.sinks.viewers import attach_viewers  # noqa: E402


def test_viewer_sink_writes_every_entity(tmp_path):
    rrd = tmp_path / "run.rrd"
    records = synthetic_records(n=30, raw=False)
    with attach_viewers(rerun_save=rrd, build_map=True) as v:
        assert v.active
        for r in records:
            v.write(r)
    found = rrd_entities(rrd)
    n_meas = sum(1 for r in records if hasattr(r, "profile"))
    n_scan = len(records) - n_meas
    for e in ENTITIES:
        assert f"/{e}" in found, (e, sorted(found))
    assert found["/radar/profile"] == n_meas
    assert found["/world/robot"] == n_meas
    assert found["/world/laser"] == n_scan
    assert found["/world/map"] >= 1


def test_inactive_viewer_is_a_no_op():
    v = attach_viewers()
    assert not v.active
    src = object()
    assert v.tee(src) is src
    v.write(synthetic_records(n=1)[0])
    v.close()


def test_map_command_rerun_save(tmp_path):
    log = tmp_path / "run.mcap"
    record_measurements(log, synthetic_records(n=60, raw=False))
    rrd = tmp_path / "map.rrd"
    exe = Path(sys.executable).with_name("radarmap")
    out = subprocess.run([str(exe), "map", str(log), "-o", str(tmp_path / "m"), "--quiet", "--rerun-save", str(rrd)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "m" / "map.npz").exists()
    found = rrd_entities(rrd)
    assert found.get("/radar/profile") == 60
    assert found.get("/world/map", 0) >= 1
    assert "/world/trajectory" in found


def test_render_rrd_png_draws_the_map_read_back(tmp_path):
    from PIL import Image
    from radarmap.sinks.rerun_sink import render_rrd_png

    rrd = tmp_path / "run.rrd"
    with attach_viewers(rerun_save=rrd, build_map=True) as v:
        for r in synthetic_records(n=30, raw=False):
            v.write(r)
    png = render_rrd_png(rrd, tmp_path / "map.png")
    img = Image.open(png)
    assert img.size[0] > 300 and img.size[1] > 300


def test_simulate_command_rerun_save(tmp_path):
    pytest.importorskip("radarmap.sim")
    rrd = tmp_path / "sim.rrd"
    exe = Path(sys.executable).with_name("radarmap")
    out = subprocess.run([str(exe), "simulate", "indoor", "-o", str(tmp_path / "s.mcap"), "--duration", "2",
                          "--rerun-save", str(rrd)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    found = rrd_entities(rrd)
    assert found.get("/radar/profile", 0) > 0 and found.get("/world/laser", 0) > 0
    assert found.get("/world/map", 0) >= 1
