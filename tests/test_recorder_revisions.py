"""A recording started just after a configuration change holds the configuration
of every revision its frames cite (frames acquired before the change are still
in flight when it starts)."""

import dataclasses

import radarmap
from radarmap.gui.recorder import GuiRecorder
from radarmap.sources.mcap import McapSource
from test_gui_helpers import indoor_records


def test_frames_citing_the_revision_before_the_recordings_get_their_own_configuration(tmp_path):
    old_config, records = indoor_records(1.0)
    new_config = radarmap.SensorConfig(samples=384)
    assert old_config.samples != new_config.samples
    stale = [dataclasses.replace(r, config_revision=1) if hasattr(r, "profile") else r for r in records]
    rec = GuiRecorder(tmp_path)
    path = rec.start("session.mcap", new_config, revision=2, earlier={1: old_config})
    for r in stale:
        rec.write(r)
    rec.stop()
    meas = [m for m in McapSource(path).measurements() if hasattr(m, "profile")]
    assert meas and all(m.config_revision == 1 for m in meas)
    assert all(m.config.samples == old_config.samples == len(m.raw_if) for m in meas)


def test_a_frame_citing_a_revision_the_recorder_never_saw_gets_what_it_knows(tmp_path):
    config, records = indoor_records(1.0)
    unknown = [dataclasses.replace(r, config_revision=7) if hasattr(r, "profile") else r for r in records]
    rec = GuiRecorder(tmp_path)
    path = rec.start("session.mcap", config, revision=3)
    for r in unknown:
        rec.write(r)
    rec.stop()
    meas = [m for m in McapSource(path).measurements() if hasattr(m, "profile")]
    assert meas and all(m.config_revision == 7 and m.config.samples == config.samples for m in meas)
