"""`radarmap gui LOG` in headless Chromium: replay with play, pause, seek and
speed, the laser overlay on demand, and the read-only configuration."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_gui_helpers import GuiProcess, launch, require_browser, screenshot, write_indoor_log  # noqa: E402


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    sync_playwright = require_browser()
    tmp = tmp_path_factory.mktemp("gui-replay")
    log = write_indoor_log(tmp / "indoor.mcap", duration_s=20.0)
    gui = GuiProcess([str(log), "--speed", "4", "--output-dir", str(tmp)], cwd=tmp)
    try:
        with sync_playwright() as pw:
            ctx, page = launch(pw, tmp)
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(gui.url)
            page.wait_for_selector("#conn.on")
            yield {"gui": gui, "page": page, "errors": errors}
            ctx.close()
    finally:
        gui.stop()


def _pos(page) -> float:
    return float(page.eval_on_selector("#seek", "el => el.value"))


def test_replay_plays_pauses_seeks_and_changes_speed(replay):
    page = replay["page"]
    page.wait_for_selector("#replay-panel:not([hidden])")
    page.wait_for_function("() => Number(document.getElementById('profile').dataset.seq) > 0")
    page.click("#pause")
    page.wait_for_function("() => document.getElementById('replay-pos').textContent.includes('paused')")
    p0 = _pos(page)
    time.sleep(1.0)
    assert abs(_pos(page) - p0) < 0.05  # paused: time stands still
    # seek back to 2 s: the map is rebuilt from the log up to there
    page.eval_on_selector("#seek", "el => { el.value = 2; el.dispatchEvent(new Event('change')); }")
    page.wait_for_function("() => document.getElementById('replay-pos').textContent.startsWith('2.0 /')")
    page.select_option("#speed", "2")
    page.wait_for_function("() => document.getElementById('replay-pos').textContent.includes('2×')")
    page.click("#play")
    page.wait_for_function("() => document.getElementById('replay-pos').textContent.includes('playing')")
    # The rate between two samples taken while playing: the start-up delay and a
    # steady display lag (a loaded machine) cancel out.
    page.wait_for_function("() => Number(document.getElementById('seek').value) > 2.2")
    t1, p1 = time.monotonic(), _pos(page)
    time.sleep(2.0)
    t2, p2 = time.monotonic(), _pos(page)
    rate = (p2 - p1) / (t2 - t1)  # log seconds per wall second at 2×
    assert 1.2 <= rate <= 2.8, (p1, p2, t2 - t1)
    assert not replay["errors"], replay["errors"]


def test_laser_overlay_on_demand(replay):
    page = replay["page"]
    page.wait_for_function("() => Number(document.getElementById('map').dataset.maps) > 0")
    page.click("#pause")  # a still map, so only the overlay can change the picture
    # A paused replay can still receive the background two-pass map of the stream so
    # far (late on a loaded machine): a toggle is judged only while no new map arrived.
    for _ in range(3):
        off, maps = _still(page, CANVAS)
        page.check("#show-laser")
        # Waits, not sleeps: a loaded machine redraws later, not differently.
        drawn = _wait(page, f"(off) => ({CANVAS})() !== off", off)
        if _maps(page) != maps:
            page.uncheck("#show-laser")
            continue
        if not drawn:
            raise AssertionError("the laser overlay draws nothing")
        screenshot(page, "map-replay-laser", "#map-panel")
        screenshot(page, "gui-replay")
        page.uncheck("#show-laser")
        restored = _wait(page, f"(off) => ({CANVAS})() === off", off)
        if _maps(page) != maps:
            continue
        if not restored:
            raise AssertionError("unchecking the overlay does not restore the map")
        break
    else:
        raise AssertionError("new maps kept arriving while the replay was paused")
    page.click("#play")


CANVAS = "() => document.getElementById('map').toDataURL()"


def _maps(page) -> int:
    return int(page.evaluate("() => Number(document.getElementById('map').dataset.maps)"))


def _wait(page, predicate: str, arg, timeout_ms: int = 20000) -> bool:
    try:
        page.wait_for_function(predicate, arg=arg, timeout=timeout_ms)
    except Exception:
        return False
    return True


def _still(page, canvas: str, timeout_s: float = 20.0) -> tuple[str, int]:
    """The canvas and map count once a paused replay's last redraw has landed:
    two reads 0.6 s apart agree."""
    deadline = time.monotonic() + timeout_s
    last = (page.evaluate(canvas), _maps(page))
    while time.monotonic() < deadline:
        time.sleep(0.6)
        now = (page.evaluate(canvas), _maps(page))
        if now == last:
            return now
        last = now
    raise AssertionError(f"the paused map kept changing for {timeout_s} s")


def test_replay_configuration_is_read_only(replay):
    page = replay["page"]
    # the form holds the log's configuration first (run alone, the test could
    # otherwise send every field as changed before the page had filled them)
    page.wait_for_function("() => document.getElementById('f-slope').value !== ''")
    page.fill("#f-divisor", "4")
    page.click("#apply")
    page.wait_for_function("() => document.getElementById('cfg-msg').textContent.length > 0 && "
                           "document.getElementById('cfg-msg').textContent !== 'applying…'")
    assert "fixed" in page.text_content("#cfg-msg")
    page.click("#revert")
