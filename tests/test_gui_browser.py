"""End to end in headless Chromium: a real `radarmap gui --server` process fed
by a real sensor server (`radarmap serve`, sim front end, the indoor scene at
the full 256 frames/s). Screenshots of every panel go to test-artifacts/gui/.

Needs /usr/bin/chromium and Playwright (scripts/install_browser.sh); skips
politely without them, or without the server binary."""

from __future__ import annotations

import json
import sys
import urllib.error
import urllib.request
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from test_gui_helpers import GuiProcess, have_server_binary, launch, require_browser, screenshot  # noqa: E402

RATE_HZ = 256


def _fast_indoor(tmp: Path) -> Path:
    """The built-in indoor scene at the sensor's full rate, driving faster."""
    from radarmap.pipeline.server import resolve_scene

    doc = yaml.safe_load(resolve_scene("indoor").read_text())
    doc["sensor"]["rate_hz"] = RATE_HZ
    doc["robot"]["trajectory"]["speed"] = 1.0
    path = tmp / "indoor-fast.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    sync_playwright = require_browser()
    if not have_server_binary():
        pytest.skip("radarmap-server binary not available (cargo build --release -p radarmap-server)")
    from radarmap.pipeline.server import start_server

    tmp = tmp_path_factory.mktemp("gui-live")
    server = start_server(_fast_indoor(tmp), bind="127.0.0.1:0", timeout_s=60)
    gui = None
    try:
        gui = GuiProcess(["--server", server.address, "--output-dir", str(tmp)], cwd=tmp)
        with sync_playwright() as pw:
            ctx, page = launch(pw, tmp)
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(gui.url)
            page.wait_for_selector("#conn.on", timeout=15000)
            # The configuration arrives after the connection: a test typing into
            # the form before it would have its value overwritten by it.
            page.wait_for_function("() => document.getElementById('d-n_bins').textContent !== '–'", timeout=15000)
            yield {"server": server, "gui": gui, "page": page, "tmp": tmp, "errors": errors}
            ctx.close()
    finally:
        if gui is not None:
            gui.stop()
        server.stop()


def _data(page, selector: str, key: str) -> float:
    v = page.eval_on_selector(selector, f"el => el.dataset.{key}")
    return float(v) if v not in (None, "") else 0.0


def test_every_measurement_reaches_the_profile_and_waterfall(live):
    # Counts, not rates: a loaded machine may draw late, and the server may drop
    # frames for the GUI as for any slow client (it counts them), but no frame the
    # GUI received may miss the waterfall. (How fast the page keeps up is a
    # figure for a benchmark, not a test.)
    from radarmap.client import RadarClient

    page = live["page"]
    page.wait_for_function("() => Number(document.getElementById('profile').dataset.seq) > 0")
    with RadarClient(live["server"].address) as c:
        def dropped() -> int:
            return sum(x["dropped"] for x in c.status()["clients"])

        seq0, rows0, d0 = _data(page, "#profile", "seq"), _data(page, "#waterfall", "rows"), dropped()
        page.wait_for_function(f"() => Number(document.getElementById('profile').dataset.seq) > {seq0 + RATE_HZ}",
                               timeout=60000)
        seq1, d1 = _data(page, "#profile", "seq"), dropped()
        # every frame between the two becomes a row (the page draws rows on
        # animation frames, so they may trail the profile), or the server
        # counted it as dropped (± the frames in flight between the readings)
        want = rows0 + (seq1 - seq0) - (d1 - d0) - 10
        page.wait_for_function(f"() => Number(document.getElementById('waterfall').dataset.rows) >= {want}",
                               timeout=60000)
        # the page follows the server: it draws a frame the server has just measured
        (frame,) = c.measure(1, raw=False)
    page.wait_for_function(f"() => Number(document.getElementById('profile').dataset.seq) >= {frame.seq}",
                           timeout=60000)
    assert _data(page, "#status", "rate") > 0
    assert _data(page, "#profile", "detections") >= 1
    screenshot(page, "profile", "#profile-panel")
    screenshot(page, "waterfall", "#waterfall-panel")
    screenshot(page, "status", "#side")
    assert not live["errors"], live["errors"]


def test_config_change_round_trips_and_invalid_shows_server_message(live):
    from radarmap.client import RadarClient
    from radarmap.errors import InputError

    page = live["page"]
    with RadarClient(live["server"].address) as c:
        rev0 = c.get_config()["revision"]
        page.fill("#f-samples", "384")
        # derived quantities follow the typing, before anything is applied
        page.wait_for_function("() => document.getElementById('d-n_bins').textContent === '193'")
        page.click("#apply")
        page.wait_for_function(f"() => document.getElementById('cfg-revision').textContent === 'revision {rev0 + 1}'")
        cfg = c.get_config()
        assert cfg["samples"] == 384 and cfg["revision"] == rev0 + 1
        page.wait_for_function(f"() => document.getElementById('st-revision').textContent === '{rev0 + 1}'")
        page.wait_for_function(  # profiles of the new configuration: 384/2+1 bins
            "() => Number(document.getElementById('profile').dataset.seq) > 0")
        # an invalid value: the server's own message appears beside the field
        with pytest.raises(InputError) as exc:
            c.set_config(samples=4096)
        page.fill("#f-samples", "4096")
        page.click("#apply")
        page.wait_for_function("() => document.getElementById('err-samples').textContent.length > 0")
        shown = page.text_content("#err-samples")
        assert shown == str(exc.value), (shown, str(exc.value))
        assert "16384" in shown
        assert "invalid" in (page.get_attribute("#f-samples", "class") or "")
        assert c.get_config()["revision"] == rev0 + 1  # unchanged by the rejected request
        screenshot(page, "config-invalid", "#config-panel")
        page.click("#revert")
        assert page.input_value("#f-samples") == "384"
        assert page.text_content("#err-samples") == ""
        screenshot(page, "config", "#config-panel")


def test_map_grows_as_the_robot_moves(live):
    page = live["page"]
    page.wait_for_function("() => Number(document.getElementById('map').dataset.knownCells) > 0")
    k0, t0 = _data(page, "#map", "knownCells"), _data(page, "#map", "trajectory")
    page.wait_for_function(
        f"() => Number(document.getElementById('map').dataset.knownCells) > {k0 * 1.1 + 50}"
        f" && Number(document.getElementById('map').dataset.trajectory) > {t0 + 5}",
        timeout=60000,  # bounds a hang: a loaded machine maps slower
    )
    screenshot(page, "map", "#map-panel")
    screenshot(page, "gui-live")


MIN_RECORDED = 300  # frames (≈ 1.2 s at 256/s)


def test_recording_produces_a_valid_mcap(live):
    from mcap.reader import make_reader
    from radarmap.sources.mcap import McapSource

    page = live["page"]
    page.fill("#record-name", "session.mcap")
    page.click("#record-start")
    page.wait_for_function("() => document.getElementById('record-msg').textContent.startsWith('recording')",
                           timeout=60000)
    # Stop after a count of frames, not a time: a loaded machine records slower.
    page.wait_for_function(
        f"() => Number((document.getElementById('record-msg').textContent.match(/(\\d+) frames/) || [0, 0])[1])"
        f" >= {MIN_RECORDED}", timeout=60000)
    page.click("#record-stop")
    page.wait_for_function("() => document.getElementById('record-msg').textContent.startsWith('wrote')",
                           timeout=60000)
    path = live["tmp"] / "session.mcap"
    assert path.exists() and not path.with_name("session.mcap.partial").exists()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None  # complete log: summary and footer written
        topics = {c.topic for c in summary.channels.values()}
        n = sum(1 for _ in reader.iter_messages(topics=["/radar/profile"]))
    assert {"/radar/config", "/radar/run_info", "/radar/profile", "/radar/raw", "/robot/pose", "/tf"} <= topics
    assert n >= MIN_RECORDED
    src = McapSource(path)
    assert src.complete
    meas = [r for r in src.measurements() if hasattr(r, "profile")]
    assert len(meas) == n
    # Every frame with the configuration it was acquired with (frames from before
    # an earlier test's change may still lead the recording), the last with the
    # server's configuration in force.
    from radarmap.client import RadarClient

    with RadarClient(live["server"].address) as c:
        cfg = c.get_config()
    for m in meas:
        assert m.config is not None and m.raw_if is not None and len(m.raw_if) == m.config.samples
        assert len(m.profile) == m.config.n_bins
    rec_cfg = meas[-1].config
    assert (rec_cfg.samples, rec_cfg.divisor) == (cfg["samples"], cfg["divisor"])
    screenshot(page, "record", "#record-panel")


def test_save_map_writes_map_files(live):
    page = live["page"]
    page.fill("#map-name", "saved-map")
    page.click("#save-map")
    page.wait_for_function("() => document.getElementById('save-msg').textContent.startsWith('saved')")
    out = live["tmp"] / "saved-map"
    assert {"map.yaml", "map.pgm", "map.png", "map.npz"} <= {p.name for p in out.iterdir()}
    from radarmap.sinks.mapfiles import read_map

    assert read_map(out).known.any()


def _request(url: str, headers: dict, data: bytes | None = None) -> int:
    req = urllib.request.Request(url, data=data, headers=headers, method="POST" if data else "GET")
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status
    except urllib.error.HTTPError as e:
        return e.code


def test_cross_origin_requests_are_refused(live):
    from websockets.exceptions import ConnectionClosed, InvalidStatus
    from websockets.sync.client import connect

    gui = live["gui"]
    base = f"http://127.0.0.1:{gui.port}"
    own = {"Origin": base}
    assert _request(base + "/api/status", {}) == 200
    assert _request(base + "/api/status", own) == 200
    assert _request(base + "/api/status", {"Origin": "http://evil.example"}) == 403
    assert _request(base + "/api/status", {"Host": f"evil.example:{gui.port}"}) == 403
    body = json.dumps({"samples": 300}).encode()
    hdr = {"Content-Type": "application/json", "Origin": "http://evil.example"}
    assert _request(base + "/api/config", hdr, body) == 403
    # a cross-site WebSocket is closed before it carries anything
    with pytest.raises((InvalidStatus, ConnectionClosed)):
        with connect(f"ws://127.0.0.1:{gui.port}/ws", origin="http://evil.example", open_timeout=5) as ws:
            ws.recv(timeout=5)
    with connect(f"ws://127.0.0.1:{gui.port}/ws", origin=base, open_timeout=5) as ws:
        assert json.loads(ws.recv(timeout=5))["type"] in ("config", "frames", "status")
