"""Reading a YAML file the user named, with one clear error line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from radarmap.errors import InputError


def read_yaml(path: str | Path, *, error: type[InputError] = InputError) -> Any:
    """The parsed document of `path`; unreadable or malformed files raise
    `error` naming the file and the first line of the parser's complaint."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
