"""Files that are whole or absent: written under a temporary name in their
directory, then renamed, so a reader never sees a half-written file.
`atomic_path` / `write_text` / `write_bytes` for ordinary files, `partial_log`
for logs (written as PATH.partial, which stays readable after a crash)."""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yields a temporary path next to `path`; renamed onto it on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp makes 0600; give the file the permissions a plain open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_bytes(path: str | Path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


@contextmanager
def staged_dir(out_dir: str | Path) -> Iterator[Path]:
    """Yields a temporary folder inside `out_dir`; on success every file in it
    is moved into `out_dir` (so a failed run leaves none of its files)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".staged-", dir=out_dir))
    try:
        yield tmp
        for p in sorted(tmp.iterdir()):
            os.replace(p, out_dir / p.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def partial_log(path: str | Path) -> Iterator[Path]:
    """Yields `PATH.partial` to write a log into; renamed onto PATH on success,
    removed on any failure, so PATH is a whole log or absent. (A killed process
    leaves PATH.partial, still readable up to its last chunk: docs/logs.md.)"""
    path = Path(path)
    partial = partial_path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        yield partial
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def partial_path(path: str | Path) -> Path:
    """Where a log is written until it is complete: PATH.partial."""
    path = Path(path)
    return path.with_name(path.name + ".partial")


def finish_partial(path: str | Path) -> Path:
    """Renames a complete PATH.partial onto PATH (for logs closed elsewhere, like the GUI's)."""
    os.replace(partial_path(path), path)
    return Path(path)
