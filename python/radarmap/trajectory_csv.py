"""trajectory.csv, the robot path radarmap writes beside maps and CARMEN
scenes: a `t,x,y,theta` header, then one pose per line (s, m, m, rad)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from radarmap.atomic import atomic_path
from radarmap.errors import InputError

HEADER = "t,x,y,theta\n"
CSV_BLOCK_ROWS = 65536


def write_trajectory_csv(rows: np.ndarray, path: Path) -> Path:
    """(N, 4) rows t,x,y,theta → CSV, written whole or not at all."""
    values = np.asarray(rows, dtype=np.float64)
    values = values.reshape(len(values), 4)
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        f.write(HEADER)
        for i in range(0, len(values), CSV_BLOCK_ROWS):  # a C-level format per block of rows
            block = values[i:i + CSV_BLOCK_ROWS]
            f.write(("%.6f,%.6f,%.6f,%.6f\n" * len(block)) % tuple(block.ravel().tolist()))
    return Path(path)


def read_trajectory_csv(path: Path) -> np.ndarray:
    """(N, 4) rows of a trajectory.csv (the header line is optional)."""
    rows = []
    for k, line in enumerate(Path(path).read_text().splitlines()):
        parts = [p.strip() for p in line.split(",")]
        if not line.strip():
            continue
        try:
            rows.append([float(v) for v in parts[:4]])
        except ValueError:
            if rows or k > 0:
                raise InputError(f"{path}: line {k + 1} {line!r}, expected numbers t,x,y,theta") from None
    if not rows:
        raise InputError(f"{path}: no rows, expected t,x,y,theta samples")
    return np.asarray(rows, dtype=np.float64)
