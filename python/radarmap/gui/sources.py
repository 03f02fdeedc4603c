"""Where the GUI's records come from: a live sensor server (`LiveSource`, via
RadarClient) or a recorded log (`ReplaySource`, via McapSource, with play,
pause, seek and speed). Both run a thread feeding `GuiState.ingest()`."""

from __future__ import annotations

import bisect
import threading
import time
from pathlib import Path
from typing import Any

from radarmap._core import SensorConfig
from radarmap.errors import InputError, RadarmapError
from radarmap.gui.state import GuiState
from radarmap.measurement import Measurement

CONFIG_FIELDS = ("pattern", "fstart", "slope", "nincr", "bw_mhz", "divisor", "samples", "padding", "window")
INT_FIELDS = ("fstart", "slope", "nincr", "divisor", "samples", "padding")


def error_field(message: str) -> str | None:
    """The configuration field an error message names ("samples: 4096 is invalid …")."""
    head = message.split(":", 1)[0].strip()
    return head if head in CONFIG_FIELDS else None


def parse_config_fields(fields: dict[str, Any]) -> dict[str, Any]:
    """Form values (strings or numbers) → typed fields; InputError names the field."""
    out: dict[str, Any] = {}
    for key, value in fields.items():
        if key not in CONFIG_FIELDS:
            raise InputError(f"{key}: unknown configuration field (expected one of {', '.join(CONFIG_FIELDS)})")
        if key in INT_FIELDS:
            try:
                f = float(value)
                if f != int(f):
                    raise ValueError
                out[key] = int(f)
            except (TypeError, ValueError, OverflowError):
                raise InputError(f"{key}: {value!r} is invalid (expected an integer)") from None
        elif key == "bw_mhz":
            try:
                out[key] = float(value)
            except (TypeError, ValueError):
                raise InputError(f"bw_mhz: {value!r} is invalid (expected a number of MHz)") from None
        else:
            out[key] = str(value)
    return out


def _sensor_config(d: dict[str, Any]) -> SensorConfig:
    return SensorConfig(**{k: d[k] for k in CONFIG_FIELDS if k in d})


class LiveSource:
    """Streams every frame of a sensor server (kind "both", so recordings keep
    the raw IF) into the state; polls the server status once a second."""

    kind = "live"

    def __init__(self, address: str, token: str | None = None, timeout_s: float = 5.0) -> None:
        from radarmap.client import RadarClient

        self.address = address
        self._client_args = dict(token=token, timeout_s=timeout_s)
        self.control = RadarClient(address, **self._client_args)
        self._stream_client = RadarClient(address, **self._client_args)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._iter = None
        self.state: GuiState | None = None

    def info(self) -> dict[str, Any]:
        return {"kind": self.kind, "address": self.address}

    def start(self, state: GuiState) -> None:
        self.state = state
        state.source_info = self.info()
        self._load_config()
        for target in (self._stream, self._poll):
            t = threading.Thread(target=target, daemon=True, name=f"gui-{target.__name__}")
            t.start()
            self._threads.append(t)

    def _load_config(self) -> dict[str, Any]:
        d = self.control.get_config()
        self.state.set_config(_sensor_config(d), int(d.get("revision", 0)))
        return d

    def _stream(self) -> None:
        assert self.state is not None
        while not self._stop.is_set():
            try:
                self._iter = self._stream_client.stream("both", reconnect=True)
                for f in self._iter:
                    if self._stop.is_set():
                        break
                    if f.revision != self.state.revision:
                        try:
                            self._load_config()
                        except RadarmapError:
                            pass
                    if f.profile is None:
                        continue
                    self.state.ingest(f.to_measurement(), dropped_total=f.client_dropped_total, odometry=f.odometry)
                self.state.error = ""
            except RadarmapError as exc:
                self.state.error = str(exc)
            except Exception as exc:  # grpc cancellation on shutdown, etc.
                if self._stop.is_set():
                    return
                self.state.error = f"stream: {exc}"
            if self._stop.wait(1.0):
                return

    def _poll(self) -> None:
        while not self._stop.wait(1.0):
            try:
                st = self.control.status()
                self.state.server_status = {
                    k: st.get(k) for k in ("acquired", "processed", "published", "healthy", "health", "config_revision",
                                           "frontend", "running", "rate_hz")
                }
            except RadarmapError as exc:
                self.state.server_status = {"healthy": False, "health": str(exc)}

    def set_config(self, fields: dict[str, Any]) -> dict[str, Any]:
        """Applies the fields on the server; InputError carries the server's message."""
        d = self.control.set_config(**parse_config_fields(fields))
        self.state.set_config(_sensor_config(d), int(d.get("revision", 0)))
        return d

    def control_replay(self, action: str, value: float | None = None) -> dict[str, Any]:
        raise InputError("replay: a live source cannot be paused or seeked (it is a sensor server)")

    def stop(self) -> None:
        self._stop.set()
        it = self._iter
        if it is not None:
            try:
                it.close()
            except Exception:
                pass
        for c in (self._stream_client, self.control):
            try:
                c.close()
            except Exception:
                pass
        for t in self._threads:
            t.join(timeout=2.0)


class ReplaySource:
    """Plays a log back in (scaled) real time; `control_replay` plays, pauses,
    seeks (the map is rebuilt up to the seek point) and sets the speed."""

    kind = "replay"
    SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)

    def __init__(self, path: str | Path, *, speed: float = 1.0, loop: bool = False, autoplay: bool = True,
                 poses: str = "truth") -> None:
        from radarmap.errors import LogError
        from radarmap.sources.mcap import McapSource

        if poses not in ("truth", "slam"):
            raise InputError(f"--poses: {poses!r} is invalid (expected truth or slam)")
        self.path = Path(path)
        # --poses slam: the records carry the log's odometry, which the SLAM reads (radar alone without it).
        self.odometry = False
        if poses == "slam":
            try:
                self.log = McapSource(self.path, poses="odometry")
                self.odometry = True
            except LogError as e:
                if "odometry" not in str(e):
                    raise
        if not self.odometry:
            self.log = McapSource(self.path)
        self.records = list(self.log.measurements())
        self.times = [r.t_s for r in self.records]
        if not self.records:
            raise InputError(f"{self.path}: the log holds no measurements")
        self.t_start = self.times[0]
        self.t_end = self.times[-1]
        self.speed = float(speed)
        self.loop = loop
        self.playing = autoplay
        self._index = 0
        self._position = self.t_start  # log time of the next record to play
        self._wall0 = time.monotonic()
        self._t0 = self.t_start
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.state: GuiState | None = None
        self.configs = getattr(self.log, "configs", {}) or {}

    def info(self) -> dict[str, Any]:
        with self._lock:
            return {"kind": self.kind, "path": str(self.path), "name": self.path.name, "playing": self.playing,
                    "speed": self.speed, "t_start": self.t_start, "t_end": self.t_end,
                    "position": self._position, "records": len(self.records), "index": self._index}

    def start(self, state: GuiState) -> None:
        self.state = state
        cfg = self.log.config
        state.set_config(cfg, 0)
        state.source_info = self.info()
        self._thread = threading.Thread(target=self._run, daemon=True, name="gui-replay")
        self._thread.start()

    def _config_for(self, rec) -> None:
        if isinstance(rec, Measurement) and rec.config_revision != self.state.revision:
            cfg = self.configs.get(rec.config_revision)
            if cfg is not None:
                self.state.set_config(cfg, rec.config_revision, rec.t_s)

    def _feed(self, rec, quiet: bool = False) -> None:
        self._config_for(rec)
        odometry = rec.robot if self.odometry and isinstance(rec, Measurement) else None
        self.state.ingest(rec, quiet=quiet, odometry=odometry)

    def _run(self) -> None:
        while not self._stop.is_set():
            batch = []
            with self._lock:
                if self.playing:
                    now_t = self._t0 + (time.monotonic() - self._wall0) * self.speed
                    j = bisect.bisect_right(self.times, now_t, lo=self._index)
                    batch = self.records[self._index:j]
                    self._index = j
                    self._position = min(now_t, self.t_end)
                    if j >= len(self.records):
                        if self.loop:
                            self._seek_locked(self.t_start)
                        else:
                            self.playing = False
                            self._position = self.t_end
            for rec in batch:
                self._feed(rec)
            self.state.source_info = self.info()
            self._stop.wait(0.005)

    def _seek_locked(self, t: float) -> None:
        t = min(max(float(t), self.t_start), self.t_end)
        j = bisect.bisect_left(self.times, t)
        self.state.reset()
        for rec in self.records[:j]:
            self._feed(rec, quiet=True)
        self._index = j
        self._position = t
        self._t0 = t
        self._wall0 = time.monotonic()

    def control_replay(self, action: str, value: float | None = None) -> dict[str, Any]:
        with self._lock:
            if action == "play":
                if self._index >= len(self.records):
                    self._seek_locked(self.t_start)
                self._t0, self._wall0 = self._position, time.monotonic()
                self.playing = True
            elif action == "pause":
                self.playing = False
            elif action == "seek":
                if value is None:
                    raise InputError("seek: a time in seconds is required (t_s)")
                self._seek_locked(value)
            elif action == "speed":
                if value is None or not 0.01 <= float(value) <= 100:
                    raise InputError(f"speed: {value!r} is invalid (expected 0.01 … 100)")
                self._t0, self._wall0 = self._position, time.monotonic()
                self.speed = float(value)
            else:
                raise InputError(f"action: {action!r} is invalid (expected play, pause, seek or speed)")
        info = self.info()
        self.state.source_info = info
        return info

    def set_config(self, fields: dict[str, Any]) -> dict[str, Any]:
        parse_config_fields(fields)
        raise InputError("config: a replayed log's configuration is fixed (connect to a server with --server to change it)")

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)


__all__ = ["LiveSource", "ReplaySource", "error_field", "parse_config_fields", "CONFIG_FIELDS"]
