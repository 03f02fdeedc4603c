"""Round trips through bags written with rosbags' own writers."""

import math

import numpy as np
import pytest
from radarmap.errors import InputError, LogError
from radarmap.measurement import LaserScan, Measurement
from radarmap.sources import RosbagSource, open_source

rosbags = pytest.importorskip("rosbags")
from rosbags.typesys import Stores, get_typestore  # noqa: E402

TS = get_typestore(Stores.ROS2_HUMBLE)
NS = 1_000_000_000
T0 = 100 * NS


def _header(t_ns, frame):
    return TS.types["std_msgs/msg/Header"](
        stamp=TS.types["builtin_interfaces/msg/Time"](sec=t_ns // NS, nanosec=t_ns % NS),
        frame_id=frame)


def _quat(yaw):
    return TS.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _tf(t_ns, parent, child, x, y, yaw):
    T = TS.types
    tr = T["geometry_msgs/msg/TransformStamped"](
        header=_header(t_ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0), rotation=_quat(yaw)))
    return T["tf2_msgs/msg/TFMessage"](transforms=[tr])


def _odom(t_ns, x, y, yaw):
    T = TS.types
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                       orientation=_quat(yaw))
    twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                                         angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0))
    return T["nav_msgs/msg/Odometry"](
        header=_header(t_ns, "odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def _scan(t_ns, ranges):
    return TS.types["sensor_msgs/msg/LaserScan"](
        header=_header(t_ns, "laser"), angle_min=-1.0, angle_max=1.0, angle_increment=0.5,
        time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=10.0,
        ranges=np.asarray(ranges, dtype=np.float32), intensities=np.zeros(0, dtype=np.float32))


def _image(t_ns, pixels, encoding="mono8"):
    h, w = pixels.shape[:2]
    data = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
    return TS.types["sensor_msgs/msg/Image"](
        header=_header(t_ns, "radar"), height=h, width=w, encoding=encoding, is_bigendian=0,
        step=data.size // h, data=data)


RADAR = np.arange(4 * 6, dtype=np.uint8).reshape(4, 6) * 10
SCANS = [[1.0, 2.0, np.inf, 4.0, 5.0], [2.0, 3.0, 4.0, np.nan, 6.0]]


def _messages(radar=RADAR, encoding="mono8"):
    """(topic, type, t_ns, msg) in time order; the robot drives +x at 1 m/s."""
    out = [("/tf_static", "tf2_msgs/msg/TFMessage", T0, _tf(T0, "base_link", "radar", 0.2, 0.1, math.pi / 2))]
    for k in range(3):
        t = T0 + k * NS
        out.append(("/tf", "tf2_msgs/msg/TFMessage", t, _tf(t, "odom", "base_link", float(k), 0.0, 0.0)))
        out.append(("/odom", "nav_msgs/msg/Odometry", t, _odom(t, float(k), 0.5, 0.1 * k)))
    out.append(("/scan", "sensor_msgs/msg/LaserScan", T0 + NS // 2, _scan(T0 + NS // 2, SCANS[0])))
    out.append(("/radar/polar", "sensor_msgs/msg/Image", T0 + NS, _image(T0 + NS, radar, encoding)))
    out.append(("/scan", "sensor_msgs/msg/LaserScan", T0 + 3 * NS // 2, _scan(T0 + 3 * NS // 2, SCANS[1])))
    return sorted(out, key=lambda m: m[2])


def _write_ros1(path, **kw):
    from rosbags.rosbag1 import Writer

    with Writer(path) as w:
        conns = {}
        for topic, typ, t, msg in _messages(**kw):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=TS)
            w.write(conns[topic], t, TS.serialize_ros1(msg, typ))
    return path


def _write_ros2(path, storage):
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=8, storage_plugin=plugin) as w:
        conns = {}
        for topic, typ, t, msg in _messages():
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=TS)
            w.write(conns[topic], t, TS.serialize_cdr(msg, typ))
    return path


@pytest.fixture(params=["ros1", "ros2-sqlite3", "ros2-mcap"])
def bag(request, tmp_path):
    if request.param == "ros1":
        return _write_ros1(tmp_path / "test.bag")
    return _write_ros2(tmp_path / "bag2", request.param.split("-")[1])


def test_round_trip(bag):
    src = open_source(bag)
    assert isinstance(src, RosbagSource)
    assert src.metadata["scan_topic"] == "/scan" and src.metadata["radar_topic"] == "/radar/polar"
    assert src.pose_source == "tf" and src.world_frame == "odom"
    recs = list(src.measurements())
    scans = [r for r in recs if isinstance(r, LaserScan)]
    radar = [r for r in recs if isinstance(r, Measurement)]
    assert len(scans) == 2 and len(radar) == 4
    # time order, relative to the bag start
    assert [round(r.t_s, 6) for r in recs] == [0.5, 1.0, 1.0625, 1.125, 1.1875, 1.5]
    a, b = scans
    np.testing.assert_array_equal(a.ranges_m, [1.0, 2.0, 10.0, 4.0, 5.0])  # inf → max range
    np.testing.assert_array_equal(b.ranges_m, [2.0, 3.0, 4.0, 10.0, 6.0])
    assert a.angle_min_rad == -1.0 and a.angle_increment_rad == 0.5 and a.max_range_m == 10.0
    assert a.robot.x_m == pytest.approx(0.5)  # interpolated between tf samples
    for k, m in enumerate(radar):
        np.testing.assert_array_equal(m.profile, RADAR[k].astype(np.float32) / 255)
        assert m.pan_rad == pytest.approx(math.remainder(-k * math.pi / 2, 2 * math.pi))
        assert m.mount.x_m == pytest.approx(0.2) and m.mount.yaw_rad == pytest.approx(math.pi / 2)
    assert radar[0].robot.x_m == pytest.approx(1.0)
    np.testing.assert_allclose(radar[0].range_m, (np.arange(6) + 0.5) * 0.0438, rtol=1e-6)


def test_odom_pose_and_topic_options(bag):
    src = RosbagSource(bag, pose_source="odom", scan_topic="/scan")
    first = next(iter(src.measurements()))
    assert (first.robot.x_m, first.robot.y_m) == (pytest.approx(0.5), pytest.approx(0.5))
    assert first.robot.theta_rad == pytest.approx(0.05)
    tr = src.trajectory()
    np.testing.assert_allclose(tr.x_m, [0, 1, 2])
    with pytest.raises(InputError, match="scan_topic '/nope': not in the bag"):
        RosbagSource(bag, scan_topic="/nope")
    with pytest.raises(InputError, match="expected sensor_msgs/msg/LaserScan"):
        RosbagSource(bag, scan_topic="/odom")


def test_radar_parameters(tmp_path):
    bag = _write_ros1(tmp_path / "p.bag")
    src = RosbagSource(bag, radar_range_resolution_m=0.1, radar_clockwise=False, radar_azimuths=8)
    radar = [r for r in src.measurements() if isinstance(r, Measurement)]
    assert radar[1].pan_rad == pytest.approx(2 * math.pi / 8)
    assert radar[0].range_m[0] == pytest.approx(0.05)


def test_corrupt_bag(tmp_path):
    good = _write_ros1(tmp_path / "g.bag").read_bytes()
    bad = tmp_path / "bad.bag"
    bad.write_bytes(good[: len(good) // 3])
    with pytest.raises(LogError, match=r"bad\.bag: cannot read ROS bag"):
        src = open_source(bad)
        list(src.measurements())


@pytest.mark.parametrize("encoding, dtype, scale", [("mono16", "<u2", 65535.0), ("32FC1", "<f4", 1.0)])
def test_wide_encodings(tmp_path, encoding, dtype, scale):
    pixels = (np.arange(4 * 6).reshape(4, 6) * 1000).astype(dtype)
    bag = _write_ros1(tmp_path / "w.bag", radar=pixels, encoding=encoding)
    radar = [r for r in RosbagSource(bag).measurements() if isinstance(r, Measurement)]
    np.testing.assert_allclose(radar[2].profile, pixels[2].astype(np.float64) / scale, rtol=1e-6)


def test_unsupported_encoding(tmp_path):
    bag = _write_ros1(tmp_path / "e.bag", radar=RADAR, encoding="rgb8")
    with pytest.raises(LogError, match=r"/radar/polar message \d+: image encoding 'rgb8'"):
        list(RosbagSource(bag).measurements())
