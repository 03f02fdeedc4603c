"""Recording what the GUI receives to an MCAP log (radarmap.recording.writer),
started and stopped from the page. The log is written under `NAME.partial`
and renamed to NAME when stopped, like `radarmap simulate` (radarmap.atomic)."""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path
from typing import Any

from radarmap._core import SensorConfig
from radarmap.atomic import finish_partial, partial_path
from radarmap.errors import InputError
from radarmap.recording import McapRecorder, RunInfo

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,120}$")


class GuiRecorder:
    """At most one recording at a time, into `directory` (names only: the page
    cannot write elsewhere)."""

    def __init__(self, directory: str | Path, source: str = "gui") -> None:
        self.directory = Path(directory)
        self.source = source
        self._lock = threading.Lock()
        self._rec: McapRecorder | None = None
        self._path: Path | None = None
        self._t0_s: float | None = None
        self._started = 0.0
        self.last: dict[str, Any] | None = None

    @property
    def active(self) -> bool:
        return self._rec is not None

    def start(self, name: str | None, config: SensorConfig, revision: int, scene_name: str = "",
              earlier: dict[int, SensorConfig] | None = None) -> Path:
        """Starts a recording in force at `revision` of `config`; `earlier`: the
        configurations of recent revisions, which frames still in flight cite."""
        name = name or time.strftime("radarmap-%Y%m%d-%H%M%S.mcap")
        if not name.endswith(".mcap"):
            name += ".mcap"
        if not _NAME.match(name):
            raise InputError(f"name: {name!r} is invalid (expected a file name of letters, digits, '.', '_' or '-')")
        with self._lock:
            if self._rec is not None:
                raise InputError(f"record: already recording to {self._path.name} (stop it first)")
            self.directory.mkdir(parents=True, exist_ok=True)
            path = self.directory / name
            partial = partial_path(path)
            info = RunInfo(source=self.source, scene_name=scene_name, config=config)
            rec = McapRecorder(partial, info).open()
            for old, old_config in sorted((earlier or {}).items()):
                rec.write_config(old_config, old, 0.0)
            if revision or earlier:
                rec.write_config(config, revision, 0.0)
            self._rec, self._path = rec, path
            self._t0_s = None
            self._started = time.monotonic()
            return path

    def write(self, record) -> None:
        with self._lock:
            if self._rec is None:
                return
            if self._t0_s is None:
                self._t0_s = record.t_s
            try:
                self._rec.write(record)
            except Exception as exc:  # e.g. records out of time order after a seek
                self.last = {"error": str(exc)}

    def write_config(self, config: SensorConfig, revision: int, t_s: float) -> None:
        with self._lock:
            if self._rec is not None:
                self._rec.write_config(config, revision, t_s)

    def stop(self) -> dict[str, Any]:
        with self._lock:
            if self._rec is None:
                raise InputError("record: not recording")
            rec, path = self._rec, self._path
            self._rec = None
            rec.close()
            finish_partial(path)
            counts = dict(rec.counts)
            self.last = {"path": str(path), "name": path.name, "counts": counts, "bytes": path.stat().st_size,
                         "seconds": round(time.monotonic() - self._started, 2)}
            return self.last

    def info(self) -> dict[str, Any]:
        with self._lock:
            if self._rec is None:
                return {"active": False, "last": self.last}
            return {"active": True, "name": self._path.name, "path": str(self._path),
                    "frames": self._rec.counts.get("/radar/profile", 0),
                    "seconds": round(time.monotonic() - self._started, 1)}

    def close(self) -> None:
        if self.active:
            self.stop()


__all__ = ["GuiRecorder"]
