"""Processing on simulated data: triangle Doppler on a moving target, CFAR on walls."""


import numpy as np
import pytest

sim = pytest.importorskip("radarmap.sim")

from radarmap import SensorConfig  # noqa: E402
from radarmap import processing as P  # noqa: E402
from radarmap.measurement import Measurement  # noqa: E402

MOVING = """
version: 1
name: moving-target
targets:
  - {{kind: corner_reflector, position: [{x0}, 0.0], rcs_dbsm: 15, velocity: [{vx}, 0.0]}}
robot:
  trajectory: {{waypoints: [[0, 0]], speed: 0.5, start_heading_deg: 0}}
sensor:
  mount: {{x: 0.0, y: 0.0, z: 0.5, yaw_deg: 0}}
  rate_hz: 20
  config: {{pattern: triangle, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}}
seed: 5
duration_s: 1.0
"""


def measurements(sim_obj, duration_s):
    return [m for m in sim_obj.run(duration_s) if isinstance(m, Measurement)]


@pytest.mark.parametrize("x0,vx", [(5.0, 1.0), (9.0, -1.0)])
def test_triangle_recovers_speed_and_sign_of_a_simulated_target(tmp_path, x0, vx):
    path = tmp_path / "moving.yaml"
    path.write_text(MOVING.format(x0=x0, vx=vx))
    s = sim.Simulator(sim.load_scene(path), seed=5)
    cfg = s.config
    assert cfg.pattern == "triangle"
    ms = measurements(s, 0.5)
    assert ms and all(m.raw_if is not None for m in ms)
    res = P.triangle_range_rate(np.stack([m.raw_if for m in ms]), cfg)
    # Radial speed: +1 m/s receding, -1 m/s approaching (the target moves along boresight).
    rate = np.median(res.range_rate_mps)
    assert rate == pytest.approx(vx, abs=0.1), res.range_rate_mps
    expected_range = np.array([x0 + vx * m.t_s for m in ms])
    np.testing.assert_allclose(res.range_m, expected_range, atol=0.25)


def test_cfar_finds_the_walls_of_a_simulated_room():
    s = sim.Simulator(sim.builtin_scene("indoor"), config=SensorConfig(), seed=2)
    ms = measurements(s, 1.0)
    assert ms
    found = 0
    for m in ms[:: max(1, len(ms) // 10)]:
        det = P.detect(m.profile, s.config, method="os-cfar", pfa=1e-3)
        assert det.threshold.shape == m.profile.shape
        strongest = int(np.argmax(np.where(np.isfinite(det.threshold), m.profile, 0)))
        # The strongest return in the measurable window is detected.
        found += int(np.any(np.abs(det.bin - strongest) <= 1))
    assert found >= 8
