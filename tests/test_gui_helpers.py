"""Helpers shared by the GUI and viewer tests (no tests here): a short log of
the built-in indoor scene, a running `radarmap gui`, the browser."""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
ARTIFACTS = REPO / "test-artifacts" / "gui"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]


def indoor_records(duration_s: float = 12.0):
    """Simulated records of the built-in indoor scene (range axes as float64,
    which the MCAP writer requires to be exactly even)."""
    from radarmap import sim

    simulator = sim.Simulator(sim.builtin_scene("indoor"))
    axis = simulator.config.range_axis_m()
    out = []
    for rec in simulator.run(duration_s):
        if hasattr(rec, "range_m"):
            rec = dataclasses.replace(rec, range_m=np.asarray(axis, dtype=np.float64))
        out.append(rec)
    return simulator.config, out


def write_indoor_log(path: Path, duration_s: float = 12.0) -> Path:
    from radarmap.recording import McapRecorder, RunInfo

    config, records = indoor_records(duration_s)
    with McapRecorder(path, RunInfo(source="simulate", scene_name="indoor", config=config)) as rec:
        for r in records:
            rec.write(r)
    return path


class GuiProcess:
    """`radarmap gui ... --port 0 --no-browser` in a subprocess; `.url` once it listens."""

    def __init__(self, args: list[str], cwd: Path, timeout_s: float = 30.0) -> None:
        exe = Path(sys.executable).with_name("radarmap")
        cmd = [str(exe), "gui", *args, "--port", "0", "--no-browser"]
        self.proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.stderr: list[str] = []
        threading.Thread(target=lambda: [self.stderr.append(line) for line in self.proc.stderr], daemon=True).start()
        found: list[str] = []

        def read() -> None:
            for line in self.proc.stdout:
                m = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
                if m:
                    found.append(m.group(1))
                    break
            for _ in self.proc.stdout:
                pass

        threading.Thread(target=read, daemon=True).start()
        t_end = time.monotonic() + timeout_s
        while not found and time.monotonic() < t_end and self.proc.poll() is None:
            time.sleep(0.05)
        if not found:
            self.stop()
            raise RuntimeError(f"radarmap gui did not start: {''.join(self.stderr)[-2000:]}")
        self.url = found[0]
        self.port = int(self.url.rsplit(":", 1)[1].strip("/"))

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)


def require_browser():
    """(playwright sync_playwright) or skip when chromium or Playwright is absent."""
    if not (os.path.exists(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        pytest.skip(f"{CHROMIUM} not found (run scripts/install_browser.sh)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install playwright)")
    return sync_playwright


def launch(pw, tmp_path: Path):
    """A headless Chromium page (fresh profile) sized for the whole GUI."""
    profile = tmp_path / "chromium-profile"
    ctx = pw.chromium.launch_persistent_context(
        str(profile), executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
        viewport={"width": 1680, "height": 1000}, timeout=30000,
    )
    ctx.set_default_timeout(15000)
    page = ctx.pages[0] if ctx.pages else ctx.new_page()
    return ctx, page


def screenshot(page, name: str, selector: str | None = None) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    if selector:
        page.locator(selector).screenshot(path=str(path))
    else:
        page.screenshot(path=str(path))
    return path


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def have_server_binary() -> bool:
    try:
        from radarmap.pipeline.server import find_server_binary

        find_server_binary(build=bool(shutil.which("cargo")))
        return True
    except Exception:
        return False


def test_a_detector_failure_is_reported_not_swallowed(monkeypatch):
    from radarmap import processing
    from radarmap.gui.state import GuiState

    config, records = indoor_records(1.0)
    state = GuiState()
    state.set_config(config, 0)

    def broken(*args, **kwargs):
        raise ValueError("detector exploded")

    monkeypatch.setattr(processing, "detect", broken)
    state.ingest(next(r for r in records if hasattr(r, "profile")))
    _, msg = state.tick(0)
    assert msg is not None  # the live view goes on
    status = state.status()
    assert status["detector_failures"] == 1 and "detector exploded" in status["detector_error"]


def test_the_live_map_is_read_outside_the_state_lock(monkeypatch):
    # Reading arc-carving's evidence into a map is most of a redraw's time; the
    # state lock is held only to copy the evidence, so ingest goes on meanwhile.
    from radarmap.gui.state import GuiState
    from radarmap.mapping import carving

    config, records = indoor_records(2.0)
    state = GuiState()
    state.set_config(config, 0)
    for r in records:
        state.ingest(r, quiet=True)
    other_thread_got_lock: list[bool] = []
    real = carving.interpret_evidence

    def probing(*args, **kwargs):
        t = threading.Thread(target=lambda: other_thread_got_lock.append(
            state.lock.acquire(timeout=2.0) and (state.lock.release() or True)))
        t.start()
        t.join()
        return real(*args, **kwargs)

    monkeypatch.setattr(carving, "interpret_evidence", probing)
    image = state.map_image()  # the first pass, read here; the two-pass map starts in the background
    state.wait_for_two_pass_map(60.0)
    assert image is not None and image["known_cells"] > 0 and image["form"] == "first-pass"
    assert len(other_thread_got_lock) == 2, "expected the first pass's read and the two-pass run's"
    assert all(other_thread_got_lock), "the lock was held while the map was read"


def test_the_saved_map_is_the_two_pass_map_of_the_stream():
    from radarmap.gui.state import GuiState
    from radarmap.mapping import Mapper
    from radarmap.measurement import Measurement

    config, records = indoor_records(6.0)
    state = GuiState()
    state.set_config(config, 0)
    for r in records:
        state.ingest(r, quiet=True)
    reference = Mapper(0.05)  # what `radarmap map` of a recording of the stream does
    for r in records:
        if isinstance(r, Measurement):
            reference.integrate(r)
    saved, expected = state.map_data(overlays=False), reference.map()
    assert saved.occupancy.shape == expected.occupancy.shape and np.array_equal(saved.occupancy, expected.occupancy)
    assert state.mapper.params["passes"] == 2
    # With --poses slam the GUI maps online (each look against the map the earlier ones left).
    assert GuiState(mapper_options={"poses": "slam"}).mapper.params["passes"] == 1


def test_the_live_view_shows_the_two_pass_map_once_it_is_ready_and_keeps_it_current():
    from radarmap.gui.state import GuiState
    from radarmap.mapping import Mapper
    from radarmap.measurement import Measurement

    config, records = indoor_records(6.0)
    half = len(records) // 2
    state = GuiState()
    state.set_config(config, 0)
    for r in records[:half]:
        state.ingest(r, quiet=True)
    first = state.map_image()
    assert first is not None and first["form"] == "first-pass"  # before the first two-pass run is done
    state.wait_for_two_pass_map(60.0)
    shown = state.map_image()
    reference = Mapper(0.05)  # both passes over the same measurements, as `radarmap map` runs them
    for r in records[:half]:
        if isinstance(r, Measurement):
            reference.integrate(r)
    expected = reference.map()
    assert shown["form"] == "two-pass" and shown["version"] == first["version"]
    assert shown["known_cells"] == int(np.count_nonzero(expected.known)) and shown["shape"] == list(expected.shape)
    # More measurements: the last two-pass map stands until a run over all of them is done.
    for r in records[half:]:
        state.ingest(r, quiet=True)
    stale = state.map_image()
    assert stale["version"] == first["version"] < state.map_version
    state.wait_for_two_pass_map(60.0)
    current = state.map_image()
    assert current["form"] == "two-pass" and current["version"] == state.map_version
    assert current["known_cells"] > shown["known_cells"]
