"""MCAP logs: valid for the mcap library, read back identically."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

sys.path.insert(0, str(Path(__file__).parent))
from radarmap import SensorConfig
from radarmap.errors import InputWarning, LogError
from radarmap.measurement import Pose2D
from radarmap.recording import McapRecorder, RunInfo, record_measurements
from radarmap.recording import topics as T
from radarmap.sources.mcap import McapSource
from recording_helpers import assert_same_records, synthetic_records  # noqa: E402


def run_info(cfg=None):
    return RunInfo(source="test", scene_name="synthetic", seed=3, scene_yaml="name: x\n", config=cfg or SensorConfig())


def test_log_is_valid_mcap_with_protobuf_topics(tmp_path):
    path = tmp_path / "run.mcap"
    recs = synthetic_records()
    counts = record_measurements(path, recs, run_info())
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == sum(counts.values())
        topics = {}
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf"
            topics[channel.topic] = schema.name
    for word in ("profile", "raw", "pose", "laser"):
        assert any(word in t for t in topics), word
    assert topics[T.POSE] == "foxglove.PoseInFrame"
    assert topics[T.TF] == "foxglove.FrameTransforms"
    assert topics[T.LASER] == "foxglove.LaserScan"
    assert topics[T.PROFILE] == "radarmap.v1.RangeProfile"
    assert topics[T.RUN_INFO] == "radarmap.v1.RunInfo"
    with open(path, "rb") as f:
        md = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert md[T.METADATA_RUN_INFO]["scene_name"] == "synthetic"


def test_records_read_back_identically(tmp_path):
    path = tmp_path / "run.mcap"
    recs = synthetic_records()
    record_measurements(path, recs, run_info())
    src = McapSource(path)
    assert src.complete
    assert_same_records(recs, list(src.measurements()))
    assert src.config == SensorConfig()
    from dataclasses import replace

    assert src.run_info == replace(run_info(), radarmap_version=src.run_info.radarmap_version)
    assert src.run_info.scene_name == "synthetic" and src.run_info.seed == 3
    assert src.run_info.scene_yaml == "name: x\n" and src.run_info.radarmap_version
    gt = src.ground_truth_poses()
    assert len(gt) > 0 and np.all(np.diff(gt.t_s) >= 0)


def test_no_raw_and_triangle_config(tmp_path):
    cfg = SensorConfig(pattern="triangle", window="hann")
    recs = synthetic_records(n=10, config=cfg, raw=False)
    path = tmp_path / "run.mcap"
    counts = record_measurements(path, recs, run_info(cfg))
    assert T.RAW not in counts
    src = McapSource(path)
    assert src.config == cfg
    assert_same_records(recs, list(src.measurements()))


def test_odometry_and_interpolated_poses(tmp_path):
    path = tmp_path / "run.mcap"
    recs = synthetic_records(n=5)
    with McapRecorder(path, run_info()) as rec:
        for r in recs:
            rec.write(r)
            rec.write_pose(r.t_s, Pose2D(r.robot.x_m + 0.1, r.robot.y_m, r.robot.theta_rad), odometry=True)
    src = McapSource(path)
    assert T.POSE_ODOM in src.topics() and len(src.odometry_poses()) == len(recs)
    a, b = src._poses.t[0], src._poses.t[1]
    mid = src._poses.at(0.5 * (a + b))
    assert min(src._poses.p[0].x_m, src._poses.p[1].x_m) <= mid.x_m <= max(src._poses.p[0].x_m, src._poses.p[1].x_m)


def test_summaryless_log_is_readable(tmp_path):
    """A log cut exactly after a finished chunk (what a killed writer leaves)."""
    path = tmp_path / "run.mcap"
    recs = synthetic_records(n=120)
    record_measurements(path, recs, run_info(), chunk_size=16 * 1024)
    data = path.read_bytes()
    chunk_ends = [end for op, end in _record_ends(data) if op == 0x06]
    cut = chunk_ends[len(chunk_ends) // 2]  # right after a whole chunk
    (tmp_path / "cut.mcap").write_bytes(data[:cut])
    src = McapSource(tmp_path / "cut.mcap")
    assert not src.complete
    back = list(src.measurements())
    assert 0 < len(back) < len(recs)
    assert_same_records(recs[: len(back)], back)


def _record_ends(data):
    import struct

    off, out = 8, []
    while off + 9 <= len(data):
        op = data[off]
        (n,) = struct.unpack_from("<Q", data, off + 1)
        off += 9 + n
        out.append((op, off))
        if op == 0x0F:
            break
    return out


def _prefix(tmp_path, data: bytes, n: int):
    p = tmp_path / f"prefix-{n}.mcap"
    p.write_bytes(data[:n])
    return p


def test_partial_file_of_a_killed_recorder_opens_by_content(tmp_path):
    """A killed `radarmap record` leaves OUT.mcap.partial: the registry sniffs the MCAP magic, not the name."""
    from radarmap.sources import open_source

    path = tmp_path / "run.mcap"
    recs = synthetic_records(n=8)
    record_measurements(path, recs, run_info())
    partial = path.rename(tmp_path / "run.mcap.partial")
    assert_same_records(recs, list(open_source(partial).measurements()))


def test_truncated_and_corrupt_logs_raise_one_log_error(tmp_path):
    path = tmp_path / "run.mcap"
    record_measurements(path, synthetic_records(n=60), run_info(), chunk_size=16 * 1024)
    data = path.read_bytes()
    ends = _record_ends(data)
    chunk_end = [end for op, end in ends if op == 0x06][1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: chunk_end - 100])  # inside the second chunk
    with pytest.raises(LogError, match=r"cut\.mcap: truncated: inside Chunk record #\d+ at offset \d+"):
        McapSource(cut, strict=True)
    # Without strict (what `radarmap map` does): everything before the cut, said once.
    with pytest.warns(InputWarning, match=r"cut\.mcap: cut off: inside Chunk record #\d+ at offset \d+") as said:
        src = McapSource(cut)
    assert len([w for w in said if issubclass(w.category, InputWarning)]) == 1
    recs = synthetic_records(n=60)
    back = list(src.measurements())
    assert 0 < len(back) < len(recs) and src.metadata["cut_off"].startswith("inside Chunk")
    assert_same_records(recs[: len(back)], back)
    # the first chunk's messages are all there (the cut is inside the second)
    first_chunk = McapSource(_prefix(tmp_path, data, [end for op, end in ends if op == 0x06][0]))
    assert len(back) >= len(list(first_chunk.measurements()))
    bad = bytearray(data)
    bad[chunk_end - 200] ^= 0xFF  # flip a byte inside the compressed chunk
    (tmp_path / "bad.mcap").write_bytes(bytes(bad))
    with pytest.raises(LogError, match=r"bad\.mcap: .*(corrupt|malformed).*offset \d+"):
        McapSource(tmp_path / "bad.mcap")
    (tmp_path / "text.mcap").write_text("hello")
    with pytest.raises(LogError, match="not an MCAP file"):
        McapSource(tmp_path / "text.mcap")


def test_sources_registry_opens_the_log(tmp_path):
    sources = pytest.importorskip("radarmap.sources")
    path = tmp_path / "run.mcap"
    recs = synthetic_records(n=8)
    record_measurements(path, recs, run_info())
    src = sources.open_source(path)
    assert type(src).__name__ == "McapSource"
    assert_same_records(recs, list(src.measurements()))


def test_uneven_range_axis_is_refused(tmp_path):
    from dataclasses import replace

    from radarmap.errors import InputError

    m = synthetic_records(n=1, laser_every=99)[0]
    bad = replace(m, range_m=np.sqrt(np.arange(m.profile.size, dtype=float)))
    with pytest.raises(InputError, match="range_m"):
        record_measurements(tmp_path / "x.mcap", [bad], run_info())
    assert math.isfinite(m.t_s)


def test_mount_tilt_reaches_the_records_and_survives_the_log(tmp_path):
    """A tilted mount (scene `sensor.mount.tilt_deg`) is carried by every measurement and by the MCAP log,
    not dropped between the simulator and Python."""
    import yaml
    from radarmap.pipeline.simulate import simulate
    from radarmap.sim import Simulator, load_scene

    scene = yaml.safe_load(open(Path(__file__).resolve().parents[1] / "python/radarmap/scenes/indoor.yaml"))
    scene.setdefault("sensor", {}).setdefault("mount", {})["tilt_deg"] = 12.0
    sim = Simulator(load_scene(scene), seed=1)
    assert math.isclose(sim.mount.tilt_rad, math.radians(12.0))
    path = tmp_path / "tilt.mcap"
    (tmp_path / "tilt.yaml").write_text(yaml.safe_dump(scene))
    simulate(str(tmp_path / "tilt.yaml"), path, duration_s=0.2, write_raw=False)
    back = [m for m in McapSource(path).measurements() if hasattr(m, "mount")]
    assert back and all(math.isclose(m.mount.tilt_rad, math.radians(12.0)) for m in back)
