"""`radarmap simulate LOG.gz`: the radar rides a real CARMEN trajectory (issue 5 interface)."""

import math

import numpy as np
from radarmap.measurement import LaserScan, Measurement
from radarmap.pipeline.simulate import simulate
from radarmap.sources import open_source


def test_carmen_log_simulates_along_the_corrected_trajectory(shared_data, tmp_path):
    log = shared_data("carmen", "aces-corrected.log.gz")
    out = tmp_path / "aces.mcap"
    simulate(str(log), out, duration_s=8.0, write_raw=False, sweep_deg=70.0)
    recs = list(open_source(out).measurements())
    meas = [r for r in recs if isinstance(r, Measurement)]
    scans = [r for r in recs if isinstance(r, LaserScan)]
    assert len(meas) > 50 and len(scans) >= 3  # ACES scans at ~0.6 Hz
    # The log's own laser scans are kept, on the simulation's clock and poses.
    log_scans = [r for r in open_source(log).measurements() if isinstance(r, LaserScan)]
    t_first = log_scans[0].t_s
    by_t = {round(s.t_s - t_first, 6): s for s in log_scans}
    for s in scans:
        ref = by_t[round(s.t_s, 6)]
        assert np.allclose(s.ranges_m, ref.ranges_m, atol=1e-3)
        assert math.isclose(s.robot.x_m, ref.robot.x_m, abs_tol=1e-6)
    # The radar's pose follows the corrected trajectory (same world frame).
    xy_scans = np.array([(s.robot.x_m, s.robot.y_m) for s in scans])
    for m in meas[::20]:
        d = np.hypot(xy_scans[:, 0] - m.robot.x_m, xy_scans[:, 1] - m.robot.y_m).min()
        assert d < 0.5
    # Mounted side-facing and sweeping ±70°.
    pans = np.array([m.pan_rad for m in meas])
    assert math.isclose(meas[0].mount.yaw_rad, math.pi / 2, abs_tol=1e-9)
    assert pans.max() > math.radians(30) and pans.min() < -math.radians(30)
    assert np.abs(pans).max() <= math.radians(70) + 1e-6
