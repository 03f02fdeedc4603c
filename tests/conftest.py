"""Shared test helpers: where the real data sets live.

The data sit beside the repository in `../shared/data` (override with the
environment variable RADARMAP_SHARED_DATA); tests that need them skip, saying
which path was missing, when they are absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path:
    env = os.environ.get("RADARMAP_SHARED_DATA")
    return Path(env) if env else (REPO_ROOT / ".." / "shared" / "data").resolve()


def shared_data_path(*parts: str) -> Path:
    """Path inside the shared data directory, or skip the test if it is absent."""
    p = shared_data_dir().joinpath(*parts)
    if not p.exists():
        pytest.skip(f"shared data {p} not found (set RADARMAP_SHARED_DATA to the data directory)")
    return p


@pytest.fixture
def shared_data():
    """Callable: shared_data("carmen", "intel-corrected.log.gz") -> Path, skipping when absent."""
    return shared_data_path
