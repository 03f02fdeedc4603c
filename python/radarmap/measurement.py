"""The records that flow from sources to the mapper and sinks.

Frames and units are in docs/conventions.md: world is x forward/east, y left,
z up; angles in radians, counter-clockwise positive; ranges in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np


@dataclass(frozen=True)
class Pose2D:
    """Planar pose of the robot in the world frame."""

    x_m: float
    y_m: float
    theta_rad: float


@dataclass(frozen=True)
class SensorMount:
    """Where the radar sits on the robot; yaw 90° faces left."""

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.5
    yaw_rad: float = math.pi / 2
    tilt_rad: float = 0.0  # elevation of the boresight, positive up


def sensor_xy_m(robot_x_m: float, robot_y_m: float, robot_theta_rad: float, mount_x_m: float,
                mount_y_m: float) -> tuple[float, float]:
    """World position of a sensor mounted at (mount_x_m, mount_y_m) in the robot frame."""
    c, s = math.cos(robot_theta_rad), math.sin(robot_theta_rad)
    return robot_x_m + c * mount_x_m - s * mount_y_m, robot_y_m + s * mount_x_m + c * mount_y_m


@dataclass(frozen=True)
class Measurement:
    """One radar measurement with everything the mapper needs.

    `range_m` and `profile` have equal length; `profile` is linear amplitude
    (ADC counts after the FFT scaling). `raw_if` is the int16 sample block
    when the source has it, `config` the radarmap.SensorConfig it was taken
    with (both needed to process the raw IF again, e.g. comb-free).
    """

    seq: int
    t_s: float
    robot: Pose2D
    mount: SensorMount
    pan_rad: float
    beamwidth_rad: float
    range_m: np.ndarray
    profile: np.ndarray
    raw_if: np.ndarray | None = None
    config_revision: int = 0
    config: Any = None

    @property
    def sensor_xy_m(self) -> tuple[float, float]:
        r = self.robot
        return sensor_xy_m(r.x_m, r.y_m, r.theta_rad, self.mount.x_m, self.mount.y_m)

    @property
    def bearing_rad(self) -> float:
        """World-frame direction of the beam's boresight."""
        return self.robot.theta_rad + self.mount.yaw_rad + self.pan_rad


class BeamRow(NamedTuple):
    """What a grid mapper reads of one measurement, as tile-parallel mapping routes it
    (radarmap.pipeline.tile_tasks): lighter than a Measurement, for sources that can
    hand it over without building one (`McapSource.beam_rows_slice`)."""

    t_s: float
    robot_x_m: float
    robot_y_m: float
    robot_theta_rad: float
    mount_x_m: float
    mount_y_m: float
    mount_z_m: float
    mount_yaw_rad: float
    pan_rad: float
    beamwidth_rad: float
    range_m: np.ndarray
    profile: np.ndarray

    @classmethod
    def of(cls, m: Measurement) -> "BeamRow":
        r, mt = m.robot, m.mount
        return cls(m.t_s, r.x_m, r.y_m, r.theta_rad, mt.x_m, mt.y_m, mt.z_m, mt.yaw_rad, m.pan_rad, m.beamwidth_rad,
                   np.asarray(m.range_m), np.asarray(m.profile))

    @property
    def sensor_xy_m(self) -> tuple[float, float]:
        return sensor_xy_m(self.robot_x_m, self.robot_y_m, self.robot_theta_rad, self.mount_x_m, self.mount_y_m)

    @property
    def bearing_rad(self) -> float:
        return self.robot_theta_rad + self.mount_yaw_rad + self.pan_rad


@dataclass(frozen=True)
class LaserScan:
    """A planar laser scan taken at `robot` (the scanner sits at the robot origin
    facing forward unless `mount_yaw_rad` says otherwise)."""

    t_s: float
    robot: Pose2D
    angle_min_rad: float
    angle_increment_rad: float
    ranges_m: np.ndarray
    max_range_m: float
    mount_yaw_rad: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class OdometryPose:
    """The robot's dead-reckoned pose at `t_s` (beside the true pose of the
    measurements; logs carry it on /robot/pose_odom_2d)."""

    t_s: float
    pose: Pose2D


def reposed(ms: list[Measurement], poses: np.ndarray) -> list[Measurement]:
    """The measurements with robot poses (n, 3) x_m, y_m, theta_rad in their place."""
    return [replace(m, robot=Pose2D(float(p[0]), float(p[1]), float(p[2]))) for m, p in zip(ms, poses)]
