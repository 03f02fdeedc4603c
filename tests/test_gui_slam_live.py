"""`radarmap gui --server ADDR --poses slam`: the live map of a sensor server's
stream is built on the SLAM's online estimate from the stream's odometry and
radar (no browser needed: the GUI's HTTP API says what it mapped)."""

from __future__ import annotations

import json
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_gui_helpers import GuiProcess, have_server_binary, write_indoor_log  # noqa: E402


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=5) as r:
        return json.loads(r.read())


def _post(url: str, body: dict) -> dict:
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def test_live_map_on_slam_poses_from_a_server_stream(tmp_path):
    if not have_server_binary():
        pytest.skip("radarmap-server binary not available (cargo build --release -p radarmap-server)")
    from radarmap.pipeline.server import resolve_scene, start_server
    from radarmap.sinks.mapfiles import read_map

    server = start_server(resolve_scene("indoor"), bind="127.0.0.1:0", timeout_s=60)
    gui = None
    try:
        gui = GuiProcess(["--server", server.address, "--poses", "slam", "--output-dir", str(tmp_path)], cwd=tmp_path)
        base = f"http://127.0.0.1:{gui.port}"
        deadline = time.monotonic() + 120.0  # bounds a hang only: three submaps take ≈ 15 s of stream
        st = _get(base + "/api/status")
        while time.monotonic() < deadline:
            st = _get(base + "/api/status")
            if (st.get("slam") or {}).get("submaps", 0) >= 3 and st["integrated"] > 0:
                break
            time.sleep(0.5)
        slam = st.get("slam") or {}
        assert st["poses"] == "slam" and slam.get("submaps", 0) >= 3, f"the SLAM closed no submaps: {st}"
        assert slam["odometry"] is True  # the simulated front end streams the robot's odometry
        assert slam["error"] == "" and st["error"] == ""
        # Only measurements of closed submaps are mapped: the map trails the stream by the open one.
        assert 0 < slam["mapped"] <= slam["measurements"] <= st["frames"]
        assert st["integrated"] == slam["mapped"]
        saved = _post(base + "/api/map/save", {"name": "slam-map"})
        assert "map.npz" in saved["files"] and "trajectory.csv" in saved["files"]
        assert read_map(tmp_path / "slam-map").known.any()
        from radarmap.trajectory_csv import read_trajectory_csv

        rows = read_trajectory_csv(tmp_path / "slam-map" / "trajectory.csv")  # the SLAM's estimate, in time order
        assert len(rows) >= slam["mapped"] and np.isfinite(rows).all() and (np.diff(rows[:, 0]) > 0).all()
    finally:
        if gui is not None:
            gui.stop()
        server.stop()


def test_gui_refuses_an_unknown_poses_value(tmp_path):
    with pytest.raises(RuntimeError, match=r"--poses: 'bogus' is invalid \(expected truth or slam\)"):
        GuiProcess(["--server", "127.0.0.1:1", "--poses", "bogus"], cwd=tmp_path, timeout_s=20)


def test_a_replay_with_slam_poses_reads_the_logs_odometry(tmp_path):
    from radarmap.gui.sources import ReplaySource
    from radarmap.gui.state import GuiState

    log = write_indoor_log(tmp_path / "indoor.mcap", duration_s=15.0)
    source = ReplaySource(log, autoplay=False, poses="slam")
    assert source.odometry  # the log's /robot/pose_odom_2d track
    state = GuiState({"poses": "slam", "resolution_m": 0.1})
    source.state = state
    source.control_replay("seek", source.t_end)  # feeds every record up to the end, quietly
    slam = state.status()["slam"]
    assert slam["odometry"] is True and slam["submaps"] >= 2 and slam["mapped"] > 0
    assert state.mapper.stats["integrated"] == slam["mapped"]
    from radarmap.errors import InputError

    with pytest.raises(InputError, match=r"--poses: 'odometry' is invalid \(expected truth or slam\)"):
        ReplaySource(log, poses="odometry")
