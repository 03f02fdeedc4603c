"""A part of an MCAP log read through its chunk index (tile-parallel mapping,
radarmap.sources.mcap_parts): parts 0 … n−1 together are exactly the records of
the whole log, poses included, while each part decompresses only a share of the
chunks; logs the index cannot describe are split by messages instead."""

import sys
from pathlib import Path

import pytest
from radarmap import SensorConfig
from radarmap.measurement import OdometryPose, Pose2D
from radarmap.recording import McapRecorder, RunInfo
from radarmap.recording import convert as cv
from radarmap.recording import topics as T
from radarmap.sources.mcap import McapSource
from radarmap.sources.mcap_parts import plan_part

sys.path.insert(0, str(Path(__file__).parent))
from recording_helpers import assert_same_records, synthetic_records  # noqa: E402

N_MEAS = 400


def _write(path, odometry=None, last=None, **recorder):
    """Profiles, poses and laser scans in 8 KiB chunks (≈ 40 chunks); `odometry(rec, m)`
    writes extra odometry messages after each measurement, `last(rec, recs)` more
    messages at the end."""
    recs = synthetic_records(n=N_MEAS, laser_every=7, raw=False)
    with McapRecorder(path, RunInfo(source="parts-test"), chunk_size=8 * 1024, write_raw=False, **recorder) as rec:
        for r in recs:
            rec.write(r)
            if odometry is not None and hasattr(r, "seq"):
                odometry(rec, r)
        if last is not None:
            last(rec, recs)
    return recs


def _every_third_odometry(rec, m):
    if m.seq % 3 == 0:
        rec.write(OdometryPose(m.t_s + 0.004, Pose2D(m.robot.x_m, 0.2, 0.1)))


def write_late_pose_log(path):
    """Odometry at every third measurement, and one more stamped mid-drive but logged
    after the last record (in the last chunk): the single process sorts it into the
    track by its stamp, so records near that stamp interpolate towards it."""
    def late(rec, recs):
        meas = [r for r in recs if hasattr(r, "seq")]
        t_late, ns = meas[200].t_s + 0.01, cv.time_ns(recs[-1].t_s + 1.0)
        rec._writer.write_message(T.POSE_ODOM_2D, cv.robot_pose(t_late, Pose2D(9.0, 9.0, 1.0), ground_truth=False),
                                  log_time=ns, publish_time=ns)

    _write(path, _every_third_odometry, late)


def _parts(path, n, **options):
    out, sources = [], []
    for k in range(n):
        src = McapSource(path, part=(k, n), **options)
        out.extend(src.measurements_slice(k, n))
        sources.append(src)
    return out, sources


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_parts_are_the_whole_log_and_each_reads_a_share_of_its_chunks(tmp_path, n):
    path = tmp_path / "log.mcap"
    _write(path)
    whole = McapSource(path)
    records, sources = _parts(path, n)
    assert_same_records(list(whole.measurements()), records)
    total = whole.metadata["chunks"]
    assert total >= 20
    plans = [plan_part(path, k, n) for k in range(n)]
    assert all(p is not None for p in plans)
    assert [p.own for p in plans] == [(total * k // n, total * (k + 1) // n) for k in range(n)]
    if n > 1:
        # A part decodes its own chunks and a few for context (configuration, poses either side).
        for src, plan in zip(sources, plans):
            own = plan.own[1] - plan.own[0]
            assert own <= src.metadata["chunks"] <= own + 4 < total


def test_a_part_whose_poses_lie_outside_the_chunks_it_read_reads_the_whole_track(tmp_path):
    """Odometry stamped 2 s behind its log time (a clock offset): the poses that bracket
    a part's last records sit in chunks the part did not read."""
    path = tmp_path / "lag.mcap"

    def odometry(rec, m):
        if m.seq % 10 == 0:
            pose = Pose2D(m.robot.x_m + 0.01, m.robot.y_m, m.robot.theta_rad)
            rec._writer.write_message(T.POSE_ODOM_2D, cv.robot_pose(m.t_s - 2.0, pose, ground_truth=False),
                                      log_time=cv.time_ns(m.t_s), publish_time=cv.time_ns(m.t_s))

    def revision(rec, recs):  # a late configuration revision: every part reads its chunk too
        rec.write_config(SensorConfig(), revision=1, t_s=recs[-1].t_s)

    _write(path, odometry, revision)
    whole = list(McapSource(path, poses="odometry").measurements())
    for n in (2, 3):
        records, sources = _parts(path, n, poses="odometry")
        assert_same_records(whole, records)
        assert any(s._whole_track for s in sources)  # the fallback really ran


def test_a_part_holding_a_pose_stamped_far_from_its_log_time_says_so(tmp_path):
    """A pose in one part's chunks that belongs elsewhere in time: the part that holds
    it reports it (tile-parallel mapping then reads every part with the whole track),
    and with `whole_track` the parts are the whole log again."""
    path = tmp_path / "late.mcap"
    write_late_pose_log(path)
    whole = list(McapSource(path, poses="odometry").measurements())
    n = 3
    off = [McapSource(path, part=(k, n), poses="odometry").metadata["pose_stamps_off"] for k in range(n)]
    assert off == [0, 0, 1]
    records, _ = _parts(path, n, poses="odometry", whole_track=True)
    assert_same_records(whole, records)


def test_channels_only_inside_chunks_give_no_plan(tmp_path):
    """mcap's Writer with repeat_channels off: the summary lists no channels, so a plan
    could not say which chunks hold what; the parts read the log whole instead."""
    path = tmp_path / "log.mcap"
    _write(path)
    dst = tmp_path / "norepeat.mcap"
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(path, "rb") as f, open(dst, "wb") as g:
        w = Writer(g, chunk_size=8 * 1024, repeat_channels=False, repeat_schemas=False)
        w.start(profile="", library="test")
        schemas, channels = {}, {}
        for schema, channel, msg in make_reader(f).iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], channel.metadata)
            w.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()
    assert plan_part(dst, 1, 3) is None
    records, _ = _parts(dst, 3)
    assert_same_records(list(McapSource(dst).measurements()), records)


def test_with_odometry_records_between_poses_get_the_same_interpolation(tmp_path):
    path = tmp_path / "odo.mcap"
    _write(path, _every_third_odometry)
    whole = list(McapSource(path, poses="odometry").measurements())
    records, sources = _parts(path, 4, poses="odometry")
    assert_same_records(whole, records)
    assert not any(s._whole_track for s in sources)


def test_a_log_without_its_index_is_split_by_messages(tmp_path):
    """Cut off (no summary, no footer): no plan, every part reads the file whole and
    keeps its share of the messages; together they are still every record once."""
    path = tmp_path / "cut.mcap"
    _write(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])
    assert plan_part(path, 0, 2) is None
    with pytest.warns(Warning, match="cut off"):
        whole = list(McapSource(path).measurements())
    with pytest.warns(Warning, match="cut off"):
        records, _ = _parts(path, 3)
    assert len(whole) > 100
    assert_same_records(whole, records)


def test_a_source_opened_for_one_part_refuses_another(tmp_path):
    path = tmp_path / "log.mcap"
    _write(path)
    src = McapSource(path, part=(0, 2))
    with pytest.raises(Exception, match="part 1 of 2 is invalid for a source opened for part 0 of 2"):
        list(src.measurements_slice(1, 2))


def test_beam_rows_are_the_measurements_the_mapper_reads(tmp_path):
    """The light rows tile-parallel parts route carry a measurement's values exactly,
    and give its sensor position and bearing bit for bit."""
    import numpy as np
    from radarmap.measurement import BeamRow, Measurement

    path = tmp_path / "log.mcap"
    _write(path)
    for k in range(3):
        src = McapSource(path, part=(k, 3))
        meas = list(src.measurements_slice(k, 3))
        rows = list(src.beam_rows_slice(k, 3))
        assert len(rows) == len(meas) > 50
        for m, r in zip(meas, rows):
            if not isinstance(m, Measurement):
                assert type(r) is type(m)
                continue
            want = BeamRow.of(m)
            for name in BeamRow._fields:
                a, b = getattr(want, name), getattr(r, name)
                assert np.array_equal(a, b) and np.asarray(a).dtype == np.asarray(b).dtype, name
            assert r.sensor_xy_m == m.sensor_xy_m and r.bearing_rad == m.bearing_rad


def test_a_chunk_that_is_not_where_the_index_says_is_one_log_error(tmp_path):
    from radarmap.errors import LogError

    path = tmp_path / "log.mcap"
    _write(path)
    plan = plan_part(path, 1, 2)
    offset, _ = plan.spans[plan.own[0]]
    data = bytearray(path.read_bytes())
    data[offset] = 0x05  # the opcode byte of the part's first chunk
    path.write_bytes(bytes(data))
    with pytest.raises(LogError, match=rf"no Chunk record .* at offset {offset} \(chunk index\)"):
        McapSource(path, part=(1, 2))


def test_a_zero_length_chunk_in_the_index_is_one_log_error(tmp_path, monkeypatch):
    from radarmap.errors import LogError
    from radarmap.sources import mcap_parts

    path = tmp_path / "log.mcap"
    _write(path)
    real = mcap_parts._summary

    def zero_length(p):
        s = real(p)
        s.chunk_indexes[3].chunk_length = 0
        return s

    monkeypatch.setattr(mcap_parts, "_summary", zero_length)
    with pytest.raises(LogError, match="no Chunk record of 0 bytes"):
        McapSource(path, part=(0, 2))


def test_poses_stamped_before_zero_or_not_finite_are_reported_not_raised(tmp_path):
    """Before 0 s every log time clamps to 0, so a stamp cannot be checked against it;
    a NaN stamp cannot be placed at all: both count as off (the driver then reads the
    whole track), neither raises."""
    import dataclasses

    def shifted(shift):
        recs = synthetic_records(n=N_MEAS, laser_every=7, raw=False)
        return [dataclasses.replace(r, t_s=r.t_s + shift) for r in recs]

    path = tmp_path / "neg.mcap"
    with McapRecorder(path, RunInfo(source="parts-test"), chunk_size=8 * 1024, write_raw=False) as rec:
        for r in shifted(-20.0):
            rec.write(r)
    assert all(McapSource(path, part=(k, 3)).metadata["pose_stamps_off"] > 0 for k in range(3))

    path = tmp_path / "nan.mcap"

    def nan_pose(rec, recs):
        ns = cv.time_ns(recs[-1].t_s + 1.0)
        rec._writer.write_message(T.POSE_ODOM_2D, cv.robot_pose(float("nan"), Pose2D(0.0, 0.0, 0.0), False),
                                  log_time=ns, publish_time=ns)

    _write(path, _every_third_odometry, nan_pose)
    off = [McapSource(path, part=(k, 3), poses="odometry").metadata["pose_stamps_off"] for k in range(3)]
    assert off == [0, 0, 1]
