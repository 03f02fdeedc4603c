"""The Lambda SLAM online (radarmap.slam.online) and the GUI's live map on its
poses (radarmap.gui.slam_map), on a simulated 90 s drive through the built-in
`indoor` scene with its noisy odometry: long enough that the robot comes back
and a loop closure re-optimises the graph."""

from __future__ import annotations

import math

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.measurement import Measurement, OdometryPose, Pose2D, reposed
from radarmap.slam.lambda_slam import SlamParams, run_slam
from radarmap.slam.online import OnlineSlam

# In 90 s the built-in room is revisited only driven the other way, which the
# default loop search skips (`loop_heading_rad`, docs/slam.md). These tests are
# about the online form and the GUI, so they search as before 2026-12-23 (any
# heading, ±2 m, ±10°), which closes this room's loop.
ANY_HEADING = {"loop_heading_rad": math.pi, "loop_window_m": 2.0, "loop_window_rad": math.radians(10)}
PARAMS = SlamParams(**ANY_HEADING)


@pytest.fixture(scope="module")
def drive():
    """(measurements, their odometry poses) of 90 s of driving."""
    from radarmap.sim import Simulator, builtin_scene

    recs = list(Simulator(builtin_scene("indoor"), seed=1).run(duration_s=90.0))
    odo = {r.t_s: r.pose for r in recs if isinstance(r, OdometryPose)}
    ms = [r for r in recs if isinstance(r, Measurement)]
    return ms, [odo[m.t_s] for m in ms]


def _array(poses: list[Pose2D]) -> np.ndarray:
    return np.array([[p.x_m, p.y_m, p.theta_rad] for p in poses])


def test_one_measurement_at_a_time_gives_the_batch_result(drive):
    ms, odo = drive
    batch = run_slam(ms, _array(odo), PARAMS)
    online = OnlineSlam(odometry=True, params=PARAMS)
    closed = [c for m, q in zip(ms, odo) if (c := online.add(m, q)) is not None]
    result = online.finish()
    assert batch.loop_attempts > 0 and batch.loops_accepted > 0  # the drive closes a loop
    # Submaps close one after another and cover the stream without gaps.
    assert [a for a, _ in closed] == [0] + [b for _, b in closed[:-1]]
    np.testing.assert_array_equal(result.anchor_index, batch.anchor_index)
    np.testing.assert_allclose(result.poses, batch.poses, atol=1e-9)
    assert result.summary() == batch.summary() and result.links == batch.links


def test_radar_alone_online_matches_the_batch_form(drive):
    ms, _ = drive
    ms = ms[:1500]  # 30 s: radar alone matches every submap, the slow case
    batch = run_slam(ms, None, PARAMS)
    online = OnlineSlam(odometry=False, params=PARAMS)
    for m in ms:
        online.add(m)
    result = online.finish()
    assert batch.matches > 0
    np.testing.assert_allclose(result.poses, batch.poses, atol=1e-9)
    assert result.summary() == batch.summary()


def test_the_pose_now_follows_the_odometry_from_the_last_anchor(drive):
    ms, odo = drive
    s = OnlineSlam(odometry=True)
    for m, q in zip(ms[:400], odo[:400]):
        s.add(m, q)
    assert s.closed < 400  # the last submap is still open
    now = s.pose_now()
    a = s.closed
    anchor = s.poses()[a - 1]  # without a loop closure the estimate is the odometry's
    np.testing.assert_allclose(anchor, _array(odo[a - 1:a])[0], atol=1e-9)
    np.testing.assert_allclose(now, _array(odo[399:400])[0], atol=1e-9)


def test_bad_input_names_the_field(drive):
    ms, odo = drive
    s = OnlineSlam(odometry=True)
    s.add(ms[10], odo[10])
    with pytest.raises(InputError, match=r"t_s: 0\.0 at measurement 1 is invalid \(expected >= 0\.2"):
        s.add(ms[0], odo[0])
    with pytest.raises(InputError, match="odometry: missing at measurement 1"):
        s.add(ms[11], None)
    with pytest.raises(InputError, match="measurements: 0 is invalid"):
        OnlineSlam(odometry=False).finish()


def test_the_gui_maps_on_the_slam_estimate_and_rebuilds_on_a_loop_closure(drive, monkeypatch):
    import functools

    from radarmap.gui.state import GuiState
    from radarmap.mapping import Mapper
    from radarmap.slam import online

    # The GUI takes no SLAM parameters: its OnlineSlam gets this test's.
    monkeypatch.setattr(online, "SlamParams", functools.partial(SlamParams, **ANY_HEADING))

    ms, odo = drive
    st = GuiState({"poses": "slam", "resolution_m": 0.1})
    for m, q in zip(ms, odo):
        st.ingest(m, odometry=q, quiet=True)
    sm = st.slam_map
    assert sm.wait(120.0)
    summary = st.status()["slam"]
    assert summary["loop_closures"] >= 1 and summary["rebuilds"] >= 1 and not summary["error"]
    assert sm.map_revision == sm.slam.revision
    # The shown pose is the SLAM's, which the loop closure moved off the odometry.
    np.testing.assert_allclose([st.latest.robot.x_m, st.latest.robot.y_m], sm.pose_now()[:2])
    assert np.hypot(*(sm.pose_now()[:2] - _array(odo[-1:])[0, :2])) > 0.05
    # The live map is the map of the closed submaps at the SLAM's current poses.
    n = sm.mapped
    assert 0 < n <= len(ms) and n == sm.slam.closed
    ref = Mapper(resolution_m=0.1, algorithm="arc-carving", passes=1)
    for m in reposed(ms[:n], sm.slam.poses()):
        ref.integrate(m)
    live, want = st.map_data(overlays=False), ref.map()
    assert live.shape == want.shape
    assert np.max(np.abs(live.layers["occupancy"] - want.layers["occupancy"])) < 1e-6
    # The overlay's path is the estimate's, ending at the pose shown.
    _, overlay = st.overlay_message(0)
    np.testing.assert_allclose(overlay["trajectory"][-1], np.round(sm.pose_now()[:2], 3))
