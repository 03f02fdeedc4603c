"""Conversions between radarmap's Python records and the protobuf messages.

Exactness matters: logs must read back bit-identical, so planar poses travel as
radarmap.v1.RobotPose (the Foxglove quaternion copy is for viewers only).
"""

from __future__ import annotations

import math

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan as FoxLaserScan
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from radarmap._core import SensorConfig
from radarmap.measurement import Pose2D, SensorMount
from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb

_PATTERN = {"saw": pb.PATTERN_SAW, "triangle": pb.PATTERN_TRIANGLE}
_PATTERN_BACK = {v: k for k, v in _PATTERN.items()}
_WINDOW = {"none": pb.WINDOW_NONE, "hann": pb.WINDOW_HANN}
_WINDOW_BACK = {v: k for k, v in _WINDOW.items()}


def time_ns(t_s: float) -> int:
    """MCAP log time (integer ns of the run clock); negative times clamp to 0."""
    return max(0, int(round(t_s * 1e9)))


def timestamp(t_s: float) -> Timestamp:
    ns = time_ns(t_s)
    return Timestamp(seconds=ns // 1_000_000_000, nanos=ns % 1_000_000_000)


def config_to_proto(c: SensorConfig, revision: int = 0) -> pb.SensorConfig:
    return pb.SensorConfig(
        pattern=_PATTERN[c.pattern],
        fstart=c.fstart,
        slope=c.slope,
        nincr=c.nincr,
        bw_mhz=c.bw_mhz,
        divisor=c.divisor,
        samples=c.samples,
        padding=c.padding,
        window=_WINDOW[c.window],
        sample_rate_hz=c.sample_rate_hz,
        range_bin_m=c.range_bin_m,
        min_range_m=c.min_range_m,
        max_range_m=c.max_range_m,
        measurement_duration_s=c.measurement_duration_s,
        max_measurement_rate_hz=c.max_measurement_rate_hz,
        revision=revision,
    )


def config_from_proto(m: pb.SensorConfig) -> SensorConfig:
    """Validates like any user configuration (ValueError naming the field)."""
    return SensorConfig(
        pattern=_PATTERN_BACK.get(m.pattern, "saw"),
        fstart=m.fstart,
        slope=m.slope,
        nincr=m.nincr,
        bw_mhz=m.bw_mhz,
        divisor=m.divisor,
        samples=m.samples,
        padding=m.padding,
        window=_WINDOW_BACK.get(m.window, "none"),
    )


def mount_to_proto(m: SensorMount) -> pb.SensorMount:
    return pb.SensorMount(x_m=m.x_m, y_m=m.y_m, z_m=m.z_m, yaw_rad=m.yaw_rad, tilt_rad=m.tilt_rad)


def mount_from_proto(m: pb.SensorMount) -> SensorMount:
    return SensorMount(x_m=m.x_m, y_m=m.y_m, z_m=m.z_m, yaw_rad=m.yaw_rad, tilt_rad=m.tilt_rad)


def robot_pose(t_s: float, p: Pose2D, ground_truth: bool) -> pb.RobotPose:
    return pb.RobotPose(t_s=t_s, x_m=p.x_m, y_m=p.y_m, theta_rad=p.theta_rad, ground_truth=ground_truth)


def yaw_quaternion(yaw_rad: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw_rad), w=math.cos(0.5 * yaw_rad))


def quaternion_yaw(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_in_frame(t_s: float, p: Pose2D) -> PoseInFrame:
    return PoseInFrame(
        timestamp=timestamp(t_s),
        frame_id="world",
        pose=Pose(position=Vector3(x=p.x_m, y=p.y_m, z=0.0), orientation=yaw_quaternion(p.theta_rad)),
    )


def transform(t_s: float, parent: str, child: str, x: float, y: float, z: float, yaw: float) -> FrameTransform:
    return FrameTransform(
        timestamp=timestamp(t_s),
        parent_frame_id=parent,
        child_frame_id=child,
        translation=Vector3(x=x, y=y, z=z),
        rotation=yaw_quaternion(yaw),
    )


def fox_laser_scan(t_s: float, ranges_m: np.ndarray, angle_min_rad: float, angle_increment_rad: float) -> FoxLaserScan:
    n = int(ranges_m.shape[0])
    return FoxLaserScan(
        timestamp=timestamp(t_s),
        frame_id="laser",
        pose=Pose(position=Vector3(), orientation=Quaternion(w=1.0)),
        start_angle=angle_min_rad,
        end_angle=angle_min_rad + angle_increment_rad * max(n - 1, 0),
        ranges=np.asarray(ranges_m, dtype=np.float64).tolist(),
    )
