"""MCAP logs of radarmap runs: `McapRecorder` writes, `McapSource` reads back.

    with McapRecorder("run.mcap", RunInfo(source="simulate", config=cfg)) as rec:
        for item in simulator.run():
            rec.write(item)
    for rec in McapSource("run.mcap").measurements(): ...

Topics, encodings and crash behaviour: docs/logs.md.
"""

from radarmap.recording.run_info import RunInfo  # noqa: F401
from radarmap.recording.topics import TOPICS  # noqa: F401
from radarmap.recording.writer import McapRecorder, record_measurements  # noqa: F401


def __getattr__(name: str):
    # The reader is imported on demand (the sources registry imports it lazily too).
    if name == "McapSource":
        from radarmap.recording.reader import McapSource

        return McapSource
    raise AttributeError(name)
