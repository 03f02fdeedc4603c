"""`radarmap simulate --rate HZ` and the run's progress reports (a bar on a
terminal, one line every few seconds otherwise)."""

import io
import subprocess
import sys
from pathlib import Path

import pytest

sim = pytest.importorskip("radarmap.sim")

from radarmap.measurement import Measurement  # noqa: E402
from radarmap.sources.mcap import McapSource  # noqa: E402

RADARMAP = Path(sys.executable).with_name("radarmap")


def run(*args):
    cmd = [str(RADARMAP)] if RADARMAP.exists() else [sys.executable, "-m", "radarmap.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=600)


def _times(path):
    return [m.t_s for m in McapSource(path).measurements() if isinstance(m, Measurement)]


def test_rate_sets_the_measurement_rate(tmp_path):
    out = tmp_path / "run.mcap"
    r = run("simulate", "indoor", "-o", str(out), "--duration", "1", "--rate", "20", "--no-raw")
    assert r.returncode == 0, r.stderr
    t = _times(out)
    assert 19 <= len(t) <= 21, len(t)
    assert all(abs((b - a) - 0.05) < 1e-9 for a, b in zip(t, t[1:]))


@pytest.mark.parametrize("bad", ["0", "-5", "nan", "inf"])
def test_bad_rate_is_one_line_naming_field_value_and_expectation(tmp_path, bad):
    out = tmp_path / "run.mcap"
    r = run("simulate", "indoor", "-o", str(out), "--duration", "1", "--rate", bad)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("radarmap: error: "), r.stderr
    assert "--rate" in lines[0] and bad in lines[0].lower() and "expected a positive, finite number" in lines[0]
    assert not out.exists() and not (tmp_path / "run.mcap.partial").exists()


def test_progress_lines_when_not_a_terminal():
    from radarmap.pipeline.simulate import _Progress

    stream = io.StringIO()  # isatty() is False, like a log file or CI
    with _Progress(100.0, stream=stream, period_s=0.0) as p:
        for k in range(1, 4):
            p.update(10.0 * k, 50 * k)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3
    assert lines[-1].startswith("simulating: 30.0/100.0 s (30%), 150 measurements, ") and " ETA " in lines[-1]
    # Unknown length: no ETA, elapsed time instead.
    stream = io.StringIO()
    with _Progress(None, stream=stream, period_s=0.0) as p:
        p.update(5.0, 10)
    assert "elapsed" in stream.getvalue() and "ETA" not in stream.getvalue()


def test_progress_is_periodic_not_per_measurement():
    from radarmap.pipeline.simulate import _Progress

    stream = io.StringIO()
    with _Progress(100.0, stream=stream, period_s=3600.0) as p:
        for k in range(1000):
            p.update(0.1 * k, k)
    assert stream.getvalue() == ""


def test_simulate_reports_progress_on_a_pipe(tmp_path, monkeypatch):
    import radarmap.pipeline.simulate as pipeline

    monkeypatch.setattr(pipeline, "PROGRESS_PERIOD_S", 0.0)
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    line = pipeline.simulate("indoor", tmp_path / "run.mcap", duration_s=0.5, write_raw=False, rate_hz=10)
    assert "5 measurements" in line or "6 measurements" in line, line
    reports = [ln for ln in err.getvalue().splitlines() if ln.startswith("simulating: ")]
    assert reports and "/0.5 s" in reports[-1] and "ETA" in reports[-1]
