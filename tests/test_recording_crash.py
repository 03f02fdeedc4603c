"""A writer killed with SIGKILL mid-stream leaves a log whose finished chunks read back."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from radarmap.sources.mcap import McapSource
from recording_helpers import assert_same_records, synthetic_records  # noqa: E402

CHILD = textwrap.dedent(
    """
    import sys, time
    sys.path.insert(0, {tests!r})
    from recording_helpers import synthetic_records
    from radarmap.recording import McapRecorder, RunInfo
    recs = synthetic_records(n=100000 // 100 * 3, laser_every=7)
    with McapRecorder({path!r}, RunInfo(source="crash-test"), chunk_size=8 * 1024) as rec:
        for i, r in enumerate(recs):
            rec.write(r)
            if i == 200:
                print("ready", flush=True)
            if i > 200:
                time.sleep(0.002)  # keep writing slowly until killed
    print("finished", flush=True)
    """
)


def test_sigkill_keeps_every_finished_chunk(tmp_path):
    path = tmp_path / "crash.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(tests=str(Path(__file__).parent), path=str(path))],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.3)
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    src = McapSource(path)
    assert not src.complete
    back = list(src.measurements())
    expected = synthetic_records(n=100000 // 100 * 3, laser_every=7)
    # Everything up to the last finished chunk, in order and unchanged; at 8 KiB
    # chunks (~5 measurements) at most a few records are lost.
    assert len(back) >= 200
    assert len(back) < len(expected)
    assert_same_records(expected[: len(back)], back)
