"""The live view of arc-carving's two-pass map: the map `radarmap map` makes
of a recording of the stream, redrawn while the stream goes on.

The GUI's mapper only keeps the looks as the measurements come. Both passes
over every look so far take longer the longer the stream (≈ 0.2 s for 12 s
of the indoor scene at 256/s, seconds for an hour), so they run here, in a
thread of their own, on a fork of the mapper (its kept looks, copied under
the state lock), one run at a time. The view shows the latest finished run,
stamped with the map version it was forked at; until the first is done the
first pass as the looks came stands in (gui/state.py).
"""

from __future__ import annotations

import logging
import threading
from typing import Any, Callable

log = logging.getLogger(__name__)


class TwoPassView:
    """Background runs of both passes on forks of a two-pass Mapper.

    `render(map_data, version)` turns a finished map into what the view sends
    (a dict). `request` is called under the caller's lock; `latest` and `wait`
    from anywhere."""

    def __init__(self, render: Callable[[Any, int], dict[str, Any]]) -> None:
        self._render = render
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._latest: tuple[dict[str, Any], Any] | None = None  # (rendered, MapData)
        self._forked_version: int | None = None
        self._runs = 0  # finished runs: read through stamp(), under the lock
        self.error: str | None = None

    def request(self, mapper: Any, version: int) -> None:
        """Start a run over `mapper`'s looks as of map version `version`, unless
        one is under way or this version has been forked already."""
        with self._lock:
            if self._thread is not None or self._forked_version == version:
                return
            self._forked_version = version
            fork = mapper.fork()  # milliseconds: the kept looks, nothing painted
            # Not a daemon: at exit the interpreter waits for the run (at most one) —
            # a daemon thread stopped inside the Rust passes aborts the process.
            self._thread = threading.Thread(target=self._run, args=(fork, version), name="two-pass-map")
            self._thread.start()

    def _run(self, fork: Any, version: int) -> None:
        try:
            m = fork.map()
            out = self._render(m, version) if m is not None and all(m.shape) else None
        except Exception as exc:  # a failed run leaves the last map standing; said once
            if self.error is None:
                log.warning("two-pass map failed: %s", exc)
            self.error = str(exc)
            out = None
        with self._lock:
            if out is not None:
                self._latest = (out, m)
                self._runs += 1
            self._thread = None

    def stamp(self) -> int:
        """Runs finished so far: changes when a newer map is ready to be shown."""
        with self._lock:
            return self._runs

    def latest(self) -> tuple[dict[str, Any], Any] | None:
        """(the rendered map, its MapData) of the last finished run, or None."""
        with self._lock:
            return self._latest

    def wait(self, timeout_s: float | None = None) -> None:
        """Until the run under way (if any) has finished."""
        with self._lock:
            t = self._thread
        if t is not None:
            t.join(timeout_s)
