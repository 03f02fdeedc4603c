"""MCAP logs of radarmap runs: `McapRecorder` writes them; the format's topics,
proto conversions and RunInfo live here too. They are read back by
`radarmap.sources.mcap.McapSource` (a source like any other).

    with McapRecorder("run.mcap", RunInfo(source="simulate", config=cfg)) as rec:
        for item in simulator.run():
            rec.write(item)
    for rec in open_source("run.mcap").measurements(): ...   # radarmap.sources

Topics, encodings and crash behaviour: docs/logs.md.
"""

from radarmap.recording.run_info import RunInfo  # noqa: F401
from radarmap.recording.topics import TOPICS  # noqa: F401
from radarmap.recording.writer import McapRecorder, record_measurements  # noqa: F401
