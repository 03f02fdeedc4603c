"""Screenshot of a radarmap .rrd in the real Rerun web viewer, headless.

    .venv/bin/python scripts/screenshot_rerun.py RUN.rrd OUT.png

Serves the recording over Rerun's gRPC proxy and its bundled web viewer on
127.0.0.1, opens it in Debian's chromium (software WebGL) through Playwright,
and saves a screenshot. Used for docs/images/rerun-viewer.png.
"""

from __future__ import annotations

import sys
import time

import rerun as rr
from playwright.sync_api import sync_playwright

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


def main(rrd: str, out: str, grpc_port: int = 9877, web_port: int = 9878, settle_s: float = 25.0) -> None:
    rr.init("radarmap", spawn=False)
    url = rr.serve_grpc(grpc_port=grpc_port)
    rr.log_file_from_path(rrd)
    rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=url)
    time.sleep(2.0)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(f"http://127.0.0.1:{web_port}/?url={url}")
        time.sleep(settle_s)  # the wasm viewer loads and renders with a software rasterizer
        page.screenshot(path=out)
        browser.close()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
