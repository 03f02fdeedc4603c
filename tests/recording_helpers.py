"""Synthetic records shared by the recording tests."""

import math

import numpy as np
from radarmap import SensorConfig
from radarmap import processing as P
from radarmap.measurement import LaserScan, Measurement, Pose2D, SensorMount


def synthetic_records(n=40, rate_hz=50.0, laser_every=5, seed=0, config=None, raw=True):
    cfg = config or SensorConfig()
    rng = np.random.default_rng(seed)
    mount = SensorMount(x_m=0.1, y_m=-0.05, z_m=0.5, yaw_rad=math.pi / 2)
    out = []
    for i in range(n):
        t = 0.013 + i / rate_hz
        robot = Pose2D(0.3 * t, 0.1 * math.sin(t), 3.0 * t - 1.0)  # theta passes ±π
        block = rng.integers(-2048, 2048, cfg.samples, dtype=np.int16)
        out.append(
            Measurement(
                seq=i,
                t_s=t,
                robot=robot,
                mount=mount,
                pan_rad=0.4 * math.sin(t),
                beamwidth_rad=math.radians(26.0),
                range_m=cfg.range_axis_m().astype(np.float32),  # records are float32
                profile=P.range_profile(block, cfg),
                raw_if=block if raw else None,
                config_revision=0,
                config=cfg,
            )
        )
        if i % laser_every == 0:
            ranges = rng.uniform(0.5, 30.0, 181)
            ranges[::17] = np.inf
            out.append(
                LaserScan(
                    t_s=t + 0.001,
                    robot=Pose2D(robot.x_m + 0.0003, robot.y_m, robot.theta_rad),
                    angle_min_rad=-math.pi / 2,
                    angle_increment_rad=math.pi / 180,
                    ranges_m=ranges,
                    max_range_m=30.0,
                )
            )
    return out


def assert_same_records(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert type(x) is type(y)
        for name in x.__dataclass_fields__:
            u, v = getattr(x, name), getattr(y, name)
            if isinstance(u, np.ndarray) or isinstance(v, np.ndarray):
                assert u is not None and v is not None, name
                assert np.asarray(u).dtype == np.asarray(v).dtype or name == "ranges_m", name
                np.testing.assert_array_equal(u, v, err_msg=name)
            elif name == "config":  # the reader hands back the logged configuration
                assert (u is None) == (v is None) and (u is None or u.to_dict() == v.to_dict()), (name, u, v)
            else:
                assert u == v, (name, u, v)
