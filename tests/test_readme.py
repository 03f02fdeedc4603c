"""The README's Python blocks run as written (they drifted once)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has Python examples"
    for code in blocks:
        namespace: dict = {}
        exec(compile(code, str(README), "exec"), namespace)  # noqa: S102 - our own documentation
    # the first block maps the indoor scene: its map must hold walls
    occ = namespace.get("occupancy")
    if occ is not None:
        assert (occ >= 0.65).sum() > 50
