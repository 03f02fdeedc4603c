"""Shared pieces of the sensor-server tests (loopback only, bounded in time):
start the real `radarmap-server` on 127.0.0.1 with an OS-chosen port."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import pytest
from radarmap.client import RadarClient
from radarmap.pipeline.server import start_server


def launch(scene="indoor", *, fast=False, extra=None, frontend="sim"):
    try:
        return start_server(scene, "127.0.0.1:0", as_fast_as_possible=fast, frontend=frontend, extra=extra)
    except Exception as exc:  # pragma: no cover - environment without cargo/binary
        pytest.skip(f"radarmap-server unavailable: {exc}")


@pytest.fixture
def server():
    srv = launch()
    yield srv
    srv.stop()


@pytest.fixture
def client(server):
    with RadarClient(server.address, timeout_s=10.0) as c:
        yield c


@dataclass
class Collector:
    """Reads a stream on a thread; `delay_s` makes it a deliberately slow client."""

    address: str
    kind: str = "profile"
    duration_s: float = 5.0
    delay_s: float = 0.0
    queue_capacity: int = 0
    seqs: list = field(default_factory=list)
    marks: list = field(default_factory=list)
    revisions: list = field(default_factory=list)
    channel_options: list = field(default_factory=list)
    client_id: int | None = None
    error: BaseException | None = None
    stop: threading.Event = field(default_factory=threading.Event)

    def start(self) -> "Collector":
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()
        return self

    def _run(self) -> None:
        try:
            with RadarClient(self.address, timeout_s=10.0, channel_options=self.channel_options) as c:
                it = c.stream(self.kind, queue_capacity=self.queue_capacity, duration_s=self.duration_s, reconnect=False)
                for f in it:
                    self.seqs.append(f.seq)
                    self.marks.append(f.client_dropped_total)
                    self.revisions.append(f.revision)
                    self.client_id = f.client_id
                    if self.stop.is_set():
                        break
                    if self.delay_s:
                        time.sleep(self.delay_s)
                it.close()
        except BaseException as exc:  # noqa: BLE001 - reported by the test
            self.error = exc

    def join(self, timeout_s: float) -> None:
        self.thread.join(timeout_s)
        assert not self.thread.is_alive(), "stream reader did not finish in time"
        if self.error is not None:
            raise self.error

    def gaps(self) -> int:
        return sum(b - a - 1 for a, b in zip(self.seqs, self.seqs[1:]))

    def assert_in_order(self) -> None:
        assert all(b > a for a, b in zip(self.seqs, self.seqs[1:])), "frames reordered"

    def assert_marks_match_gaps(self) -> None:
        """Each frame's client_dropped_total equals the gaps seen before it."""
        g = 0
        base = self.marks[0] if self.marks else 0
        for i in range(1, len(self.seqs)):
            g += self.seqs[i] - self.seqs[i - 1] - 1
            assert self.marks[i] - base == g, f"frame {self.seqs[i]}: dropped mark {self.marks[i]} vs gaps {g}"
