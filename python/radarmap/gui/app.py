"""The GUI's web server: Starlette on uvicorn, bound to 127.0.0.1.

Routes
- `GET /` and `/static/*`: the page (plain ES modules, python/radarmap/gui/static)
- `GET /api/config`, `POST /api/config` {field: value, …}: the sensor configuration;
  a rejected change answers 400 {"error": message, "field": name}
- `GET /api/status`
- `POST /api/replay` {"action": play|pause|seek|speed, "value": x}
- `POST /api/record` {"action": "start", "name": "x.mcap"} | {"action": "stop"}
- `POST /api/map/save` {"name": "dir"}: map files (radarmap.sinks.mapfiles) in the output directory
- `WS /ws`: server → page messages `frames` (≈30/s, every waterfall row since the
  last message plus the latest profile), `status` (2/s), `config` (on change),
  `overlay` (trajectory, laser; 2/s) and `map` (a downsampled PNG, 2/s)

Cross-origin requests are refused: the Host header must name this server on a
loopback name, and an Origin header, when present (always, for WebSockets and
POSTs from a browser), must be this server's own origin.
"""

from __future__ import annotations

import asyncio
import json
import re
import socket
import sys
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send
from starlette.websockets import WebSocket, WebSocketDisconnect

from radarmap.errors import InputError, RadarmapError
from radarmap.gui.recorder import GuiRecorder
from radarmap.gui.sources import error_field
from radarmap.gui.state import GuiState

STATIC_DIR = Path(__file__).resolve().parent / "static"
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
FRAME_PERIOD_S = 1 / 30
STATUS_PERIOD_S = 0.5
MAP_PERIOD_S = 0.5
# A map render holds the state's lock (the mapper is not thread-safe) and grows
# with the map: the next one waits at least this many times as long as the last
# took, so rendering never holds the stream up more than a fifth of the time.
MAP_RENDER_DUTY = 5.0
_DIR_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,120}$")


class OriginGuard:
    """ASGI middleware refusing requests whose Host is not this server (DNS
    rebinding) or whose Origin is another site (cross-site requests, CSWSH)."""

    def __init__(self, app: ASGIApp, port_ref: dict) -> None:
        self.app = app
        self.port_ref = port_ref

    def allowed(self, headers: dict[str, str]) -> str | None:
        port = self.port_ref["port"]
        hosts = {f"{n}:{port}" for n in LOOPBACK_NAMES}
        host = headers.get("host", "")
        if host not in hosts:
            return f"host {host!r} is not this server (expected 127.0.0.1:{port})"
        origin = headers.get("origin")
        if origin is not None and origin not in {f"http://{h}" for h in hosts}:
            return f"origin {origin!r} is not allowed (cross-origin requests are refused)"
        return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
        why = self.allowed(headers)
        if scope["type"] == "websocket" and why is None and "origin" not in headers:
            why = "a WebSocket needs an Origin header"
        if why is None:
            await self.app(scope, receive, send)
            return
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            await send({"type": "websocket.close", "code": 1008, "reason": why[:120]})
            return
        await PlainTextResponse(f"forbidden: {why}", status_code=403)(scope, receive, send)


class GuiApp:
    """The backend: one source, the state it feeds, the recorder, the viewers."""

    def __init__(self, source: Any, *, output_dir: str | Path = ".", viewer: Any = None,
                 mapper_options: dict | None = None) -> None:
        self.source = source
        self.output_dir = Path(output_dir)
        self.recorder = GuiRecorder(self.output_dir, source="gui-" + source.kind)
        self.viewer = viewer
        self.state = GuiState(mapper_options, viewer=viewer, recorder=self.recorder)
        self.port_ref = {"port": 0}
        self.started = False

    # -- lifecycle -----------------------------------------------------------
    def start(self) -> None:
        if not self.started:
            self.source.start(self.state)
            self.started = True

    def stop(self) -> None:
        try:
            self.source.stop()
        finally:
            try:
                self.recorder.close()
            finally:
                if self.viewer is not None:
                    self.viewer.close()

    # -- HTTP ----------------------------------------------------------------
    async def index(self, request: Request) -> Response:
        return FileResponse(STATIC_DIR / "index.html", headers={"Cache-Control": "no-store"})

    async def _json(self, request: Request) -> dict[str, Any]:
        try:
            body = await request.json()
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise InputError("body: not valid JSON") from None
        if not isinstance(body, dict):
            raise InputError("body: expected a JSON object")
        return body

    @staticmethod
    def _error(exc: Exception, status: int = 400) -> JSONResponse:
        msg = str(exc)
        return JSONResponse({"error": msg, "field": error_field(msg)}, status_code=status)

    async def get_config(self, request: Request) -> Response:
        return JSONResponse(await asyncio.to_thread(self.state.config_message))

    async def post_config(self, request: Request) -> Response:
        try:
            body = await self._json(request)
            await asyncio.to_thread(self.source.set_config, body)
        except InputError as exc:
            return self._error(exc)
        except RadarmapError as exc:
            return self._error(exc, 502)
        return JSONResponse(await asyncio.to_thread(self.state.config_message))

    async def get_status(self, request: Request) -> Response:
        return JSONResponse(await asyncio.to_thread(self.state.status))

    async def post_replay(self, request: Request) -> Response:
        try:
            body = await self._json(request)
            value = body.get("value")
            info = await asyncio.to_thread(
                self.source.control_replay, str(body.get("action", "")), None if value is None else float(value)
            )
        except (InputError, ValueError, TypeError) as exc:
            return self._error(exc)
        return JSONResponse(info)

    async def post_record(self, request: Request) -> Response:
        try:
            body = await self._json(request)
            action = body.get("action")
            if action == "start":
                st = self.state
                with st.lock:
                    cfg, rev, earlier = st.config, st.revision, {r: c for r, c in st.configs.items() if r != st.revision}
                path = self.recorder.start(body.get("name") or None, cfg, rev, earlier=earlier)
                return JSONResponse({"recording": True, "path": str(path), "name": path.name})
            if action == "stop":
                out = await asyncio.to_thread(self.recorder.stop)
                return JSONResponse({"recording": False, **out})
            raise InputError(f"action: {action!r} is invalid (expected start or stop)")
        except InputError as exc:
            return self._error(exc)

    async def post_save_map(self, request: Request) -> Response:
        try:
            body = await self._json(request)
            name = body.get("name") or "map"
            if not isinstance(name, str) or not _DIR_NAME.match(name):
                raise InputError(f"name: {name!r} is invalid (expected a directory name of letters, digits, '.', '_' or '-')")
            m = await asyncio.to_thread(self.state.map_data)
            if m is None:
                raise InputError("map: nothing mapped yet")
            from radarmap.sinks.mapfiles import write_map

            outdir = self.output_dir / name
            paths = await asyncio.to_thread(write_map, outdir, m)
            rows = await asyncio.to_thread(self.state.slam_rows)
            if rows is not None and len(rows):  # --poses slam: the trajectory the map was built on
                from radarmap.trajectory_csv import write_trajectory_csv

                paths["trajectory"] = await asyncio.to_thread(write_trajectory_csv, rows, outdir / "trajectory.csv")
        except InputError as exc:
            return self._error(exc)
        return JSONResponse({"dir": str(outdir), "files": sorted(p.name for p in paths.values())})

    # -- WebSocket -----------------------------------------------------------
    async def ws(self, websocket: WebSocket) -> None:
        await websocket.accept()
        st = self.state
        cursor = 0
        laser_version = -1
        config_version = -1
        map_stamp: tuple[int, int] = (-1, -1)
        sent_map: tuple[int, str | None] = (-1, None)
        loop = asyncio.get_running_loop()
        next_status = next_map = 0.0
        try:
            while True:
                now = loop.time()
                msgs: list[dict] = []
                # Everything that takes the state's lock runs in a thread: the event loop
                # (and every HTTP request) must not wait while a map render holds it.
                if st.config_version != config_version:
                    cm = await asyncio.to_thread(st.config_message)
                    config_version = cm["version"]
                    msgs.append(cm)
                cursor, fm = await asyncio.to_thread(st.tick, cursor)
                if fm is not None:
                    msgs.append(fm)
                if now >= next_status:
                    next_status = now + STATUS_PERIOD_S
                    msgs.append(await asyncio.to_thread(st.status))
                    laser_version, om = await asyncio.to_thread(st.overlay_message, laser_version)
                    if om is not None:
                        msgs.append(om)
                if now >= next_map and st.map_stamp() != map_stamp:
                    t_render, stamp = loop.time(), st.map_stamp()
                    mm = await asyncio.to_thread(st.map_image)
                    next_map = now + max(MAP_PERIOD_S, MAP_RENDER_DUTY * (loop.time() - t_render))
                    if mm is not None:
                        map_stamp = stamp  # taken before the render: a run finished meanwhile is sent next
                        if (mm["version"], mm.get("form")) != sent_map:  # the last two-pass map again: not resent
                            sent_map = (mm["version"], mm.get("form"))
                            msgs.append(mm)
                for m in msgs:
                    await websocket.send_text(json.dumps(m, separators=(",", ":")))
                await asyncio.sleep(max(0.0, FRAME_PERIOD_S - (loop.time() - now)))
        except (WebSocketDisconnect, RuntimeError, ConnectionError):
            return

    def asgi(self) -> ASGIApp:
        routes = [
            Route("/", self.index),
            Route("/api/config", self.get_config, methods=["GET"]),
            Route("/api/config", self.post_config, methods=["POST"]),
            Route("/api/status", self.get_status, methods=["GET"]),
            Route("/api/replay", self.post_replay, methods=["POST"]),
            Route("/api/record", self.post_record, methods=["POST"]),
            Route("/api/map/save", self.post_save_map, methods=["POST"]),
            WebSocketRoute("/ws", self.ws),
            Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
        ]
        return OriginGuard(Starlette(routes=routes), self.port_ref)


def bind_socket(port: int, host: str = "127.0.0.1") -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise InputError(f"--port: {port} cannot be used on {host} ({exc.strerror})") from None
    sock.listen(64)
    sock.setblocking(False)
    return sock


def serve(gui: GuiApp, port: int = 8050, *, open_browser: bool = True, host: str = "127.0.0.1") -> None:
    """Runs the GUI until interrupted; prints `radarmap gui: http://127.0.0.1:P/`."""
    import uvicorn

    sock = bind_socket(port, host)
    gui.port_ref["port"] = sock.getsockname()[1]
    url = f"http://{host}:{gui.port_ref['port']}/"
    gui.start()
    config = uvicorn.Config(gui.asgi(), log_level="warning", ws="websockets-sansio", lifespan="off",
                            ws_per_message_deflate=True, timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)
    print(f"radarmap gui: {url}", flush=True)
    print(f"radarmap gui: source {gui.state.source_info}", file=sys.stderr, flush=True)
    if open_browser:
        import webbrowser

        try:
            webbrowser.open(url)
        except Exception:
            pass
    try:
        server.run(sockets=[sock])
    finally:
        gui.stop()


__all__ = ["GuiApp", "OriginGuard", "serve", "bind_socket", "STATIC_DIR"]
