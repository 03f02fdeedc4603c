"""Checking a log's time stamps and recovering a usable time base when they are broken.

Several public Radish/CARMEN logs carry stamps with six significant digits: every scan of a log shares one
stamp, or a few hundred scans share each of a handful. Read as they are, such a log is one pose (or a crawl
between two poses for hours). `check_stamps` tells such stamps from good ones; `recover_times` spaces the
scans, kept in log order, by the path the robot travels between them at a nominal speed, or by a fixed
period. Both are stated in the source's metadata, and the source warns once with the numbers.
"""

from __future__ import annotations

import math
import warnings
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import asdict, dataclass
from typing import Iterator

import numpy as np

from radarmap.errors import InputError, InputWarning, LogError

DEFAULT_SPEED_M_PER_S = 0.5
"""Nominal speed of an indoor robot (Pioneer-class robots of the Radish logs drive 0.3–0.7 m/s)."""
DEFAULT_TURN_RATE_RAD_PER_S = math.radians(30.0)
"""Nominal turn rate: a scan taken while turning on the spot is still spaced in time."""
MIN_SCAN_PERIOD_S = 0.05
"""Scans of a robot at rest are spaced at least this much (a 20 Hz scanner's period)."""
MAX_NON_INCREASING_FRACTION = 0.05
"""Stamps are called broken when more than this fraction of consecutive scans do not advance in time."""


_REQUESTED: ContextVar[dict] = ContextVar("radarmap_timebase", default={})


@contextmanager
def timebase_options(*, speed_m_per_s: float | None = None, scan_period_s: float | None = None) -> Iterator[None]:
    """Within the block, every log opened (a command opens its log in several places: truth, scene,
    trajectory) recovers its time base as asked, as if the options were given to each source."""
    token = _REQUESTED.set({k: v for k, v in (("speed_m_per_s", speed_m_per_s), ("scan_period_s", scan_period_s))
                            if v is not None})
    try:
        yield
    finally:
        _REQUESTED.reset(token)


def requested_options() -> dict:
    """The options of the enclosing `timebase_options` block (empty outside one)."""
    return dict(_REQUESTED.get())


@dataclass(frozen=True)
class StampCheck:
    """What the stamps of a log's scans (in log order) look like."""

    n_scans: int
    n_distinct: int
    n_repeated: int  # consecutive scans with the same stamp
    n_backwards: int  # consecutive scans whose stamp decreases
    resolution_s: float  # smallest step between distinct stamps (inf with one stamp)

    @property
    def broken(self) -> bool:
        if self.n_scans < 2:
            return False
        return (self.n_repeated + self.n_backwards) > MAX_NON_INCREASING_FRACTION * (self.n_scans - 1)

    def describe(self) -> str:
        res = "one stamp" if not math.isfinite(self.resolution_s) else f"resolution {self.resolution_s:g} s"
        return (f"{self.n_scans} scans carry {self.n_distinct} distinct time stamps ({res}; "
                f"{self.n_repeated} repeated, {self.n_backwards} going backwards)")


def check_stamps(t_s: np.ndarray) -> StampCheck:
    t = np.asarray(t_s, dtype=np.float64)
    dt = np.diff(t)
    distinct = np.unique(t)
    steps = np.diff(distinct)
    return StampCheck(
        n_scans=int(t.size),
        n_distinct=int(distinct.size),
        n_repeated=int(np.count_nonzero(dt == 0)),
        n_backwards=int(np.count_nonzero(dt < 0)),
        resolution_s=float(steps.min()) if steps.size else math.inf,
    )


def recover_times(xy_m: np.ndarray, theta_rad: np.ndarray, *, speed_m_per_s: float | None = None,
                  scan_period_s: float | None = None) -> tuple[np.ndarray, str]:
    """Times (from 0) for scans in log order at poses `xy_m` (N, 2), `theta_rad` (N,), and how they were made.

    With `scan_period_s` the scans are that far apart. Otherwise each step takes as long as its path at
    `speed_m_per_s` (default DEFAULT_SPEED_M_PER_S), its turn at the nominal turn rate, or the shortest scan
    period, whichever is longest, so a robot at rest or turning on the spot still moves forward in time.
    """
    if scan_period_s is not None:
        if not (math.isfinite(scan_period_s) and scan_period_s > 0):
            raise InputError(f"scan-period: {scan_period_s} is invalid (expected seconds > 0)")
        n = len(theta_rad)
        return np.arange(n, dtype=np.float64) * scan_period_s, f"fixed scan period {scan_period_s:g} s"
    speed = DEFAULT_SPEED_M_PER_S if speed_m_per_s is None else speed_m_per_s
    if not (math.isfinite(speed) and speed > 0):
        raise InputError(f"speed: {speed} is invalid (expected m/s > 0)")
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    step_m = np.hypot(*np.diff(xy, axis=0).T)
    turn_rad = np.abs(np.angle(np.exp(1j * np.diff(np.asarray(theta_rad, dtype=np.float64)))))
    dt = np.maximum.reduce([step_m / speed, turn_rad / DEFAULT_TURN_RATE_RAD_PER_S,
                            np.full(step_m.shape, MIN_SCAN_PERIOD_S)])
    return np.concatenate([[0.0], np.cumsum(dt)]), f"path at {speed:g} m/s"


def warn_recovered(path: object, check: StampCheck, method: str) -> dict:
    """Warns once about a recovered time base and returns the metadata entry that records it."""
    warnings.warn(f"{path}: broken time stamps: {check.describe()}; every scan is kept in log order and "
                  f"spaced by the {method} (--speed or --scan-period to change)", InputWarning, stacklevel=3)
    return {"recovered": True, "method": method, **asdict(check)}


def recovered_timebase(metadata: dict) -> str | None:
    """'recovered: <method>' when the source re-timed its scans, else None (for descriptions and metadata)."""
    tb = metadata.get("timebase") or {}
    return f"recovered: {tb.get('method')}" if tb.get("recovered") else None


class StampOrder:
    """The stamps of one stream (a topic, a list of scans) in the order the file holds them. Time going back is
    an error naming the record (a mapper given such a log would mix the past into the present); a stamp
    repeated is counted, and `report` says so once."""

    def __init__(self, path: object, stream: str) -> None:
        self.path, self.stream = path, stream
        self.last: float | None = None
        self.repeated = 0

    def add(self, t: float, where: str) -> None:
        if self.last is not None:
            if t < self.last:
                raise LogError(f"{self.path}: {where}: time goes back on {self.stream} from {self.last!r} to "
                                 f"{t!r} (expected stamps that never decrease in file order)")
            self.repeated += t == self.last
        self.last = t

    def report(self, metadata: dict) -> None:
        """Counts repeats into metadata['repeated_stamps'][stream]; warns once when there are any."""
        metadata.setdefault("repeated_stamps", {})[self.stream] = self.repeated
        if self.repeated:
            warnings.warn(f"{self.path}: {self.repeated} records of {self.stream} repeat the previous time stamp",
                          InputWarning, stacklevel=3)
