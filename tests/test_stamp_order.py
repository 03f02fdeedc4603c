"""Sources with their own stamps (MCAP, ROS bags, Oxford): time going back in file order is one error naming the
record; repeated stamps are counted and said once."""

import warnings

import pytest
from radarmap.errors import InputWarning, LogError
from radarmap.sources.timebase import StampOrder


def test_stamp_order_names_the_record_and_counts_repeats():
    order = StampOrder("run.mcap", "/radar/profile")
    for i, t in enumerate([1, 2, 2, 3, 3, 3]):
        order.add(t, f"message #{i + 1}")
    meta: dict = {}
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        order.report(meta)
    assert meta["repeated_stamps"]["/radar/profile"] == 3
    assert len(said) == 1 and issubclass(said[0].category, InputWarning) and "3 records" in str(said[0].message)
    with pytest.raises(LogError, match=r"run\.mcap: message #7: time goes back on /radar/profile from 3 to 2"):
        order.add(2, "message #7")


def test_mcap_measurement_going_back_is_refused(tmp_path):
    from dataclasses import replace

    from radarmap.recording import record_measurements
    from radarmap.sources.mcap import McapSource
    from recording_helpers import synthetic_records
    from test_recording_roundtrip import run_info

    recs = [r for r in synthetic_records(n=6, laser_every=99)]
    recs[4] = replace(recs[4], t_s=recs[1].t_s)  # written after #3 but stamped before it
    path = tmp_path / "back.mcap"
    record_measurements(path, recs, run_info())
    with pytest.raises(LogError, match=r"back\.mcap: message #\d+ \(/radar/(raw|profile), log time \d+ ns\): time goes back"):
        McapSource(path)


def test_oxford_scan_going_back_is_refused(tmp_path):
    from radarmap.sources import OxfordRadarSource
    from test_sources_oxford import _tiny_dir

    d, stamps, _ = _tiny_dir(tmp_path, n_scans=3)
    (d / "radar.timestamps").write_text(f"{stamps[0]} 1\n{stamps[2]} 1\n{stamps[1]} 1\n")
    with pytest.raises(LogError, match=r"radar\.timestamps: scan 3: time goes back"):
        OxfordRadarSource(d)


def test_rosbag_header_stamp_going_back_is_refused(tmp_path, monkeypatch):
    pytest.importorskip("rosbags")
    import test_sources_rosbag as rb
    from radarmap.sources import RosbagSource

    good = rb._messages()
    scans = [i for i, m in enumerate(good) if m[0] == "/scan"]
    # the second scan's header says it was taken before the first (bag times stay in order)
    topic, typ, t, _msg = good[scans[1]]
    good[scans[1]] = (topic, typ, t, rb._scan(good[scans[0]][2] - 1, rb.SCANS[1]))
    monkeypatch.setattr(rb, "_messages", lambda **kw: good)
    bag = rb._write_ros1(tmp_path / "back.bag")
    with pytest.raises(LogError, match=r"back\.bag: message #\d+ \(/scan, header stamp \d+ ns\): time goes back"):
        list(RosbagSource(bag, scan_topic="/scan").measurements())


def test_oxford_repeated_scan_stamp_is_counted_and_said(tmp_path):
    from radarmap.sources import OxfordRadarSource
    from test_sources_oxford import _tiny_dir

    d, stamps, _ = _tiny_dir(tmp_path, n_scans=3)
    (d / "radar.timestamps").write_text(f"{stamps[0]} 1\n{stamps[1]} 1\n{stamps[1]} 1\n")
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        src = OxfordRadarSource(d)
    assert [str(w.message) for w in said if "repeat" in str(w.message)] == \
        [f"{d / 'radar.timestamps'}: 1 records of radar.timestamps repeat the previous time stamp"]
    assert src.metadata["repeated_stamps"]["radar.timestamps"] == 1
