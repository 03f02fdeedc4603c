"""Timing helpers shared by the bench modules."""

from __future__ import annotations

import os
import time
from typing import Callable

THREAD_VARS = ("RAYON_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def pin_single_thread() -> None:
    """One core for every thread pool that reads these at start-up (rayon is
    lazy, so setting them before the first parallel call is enough for Rust)."""
    for var in THREAD_VARS:
        os.environ[var] = "1"


def best_rate(fn: Callable[[], int], *, min_time_s: float = 0.5, repeats: int = 3) -> float:
    """Items per second of `fn` (which returns how many items it did): each of
    `repeats` rounds calls it until at least `min_time_s` has passed; the best
    round wins (least disturbed by other load)."""
    fn()  # warm-up: plans, caches, lazy imports
    best = 0.0
    for _ in range(repeats):
        items, t0 = 0, time.perf_counter()
        while True:
            items += fn()
            dt = time.perf_counter() - t0
            if dt >= min_time_s:
                break
        best = max(best, items / dt)
    return best


def settings(quick: bool) -> dict:
    """Shorter rounds for --quick (smoke tests); the numbers are then rough."""
    return {"min_time_s": 0.05, "repeats": 1} if quick else {"min_time_s": 0.5, "repeats": 3}
