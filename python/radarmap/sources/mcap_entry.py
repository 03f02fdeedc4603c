"""Registry entry for radarmap's own MCAP recordings.

The reader lives in `radarmap.recording.reader.McapSource`; it is imported only
when an MCAP file is opened, so the sources package works without it. MCAP
files with the "ros2" profile are ROS 2 bags and go to the rosbag source.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

from radarmap.errors import InputError
from radarmap.sources.base import Source, has_suffix, read_head, register_source

MCAP_MAGIC = b"\x89MCAP0\r\n"


def mcap_profile(path: Path) -> str | None:
    """The profile string of an MCAP file's header record, None if not MCAP."""
    head = read_head(path, 256)
    if not head.startswith(MCAP_MAGIC) or len(head) < 21 or head[8] != 0x01:
        return None
    (n,) = struct.unpack_from("<I", head, 17)
    return head[21 : 21 + n].decode("utf-8", errors="replace")


@register_source
class LazyMcapSource(Source):
    """Opens a radarmap MCAP log through `radarmap.recording.reader.McapSource`."""

    kind = "mcap"
    extensions = (".mcap",)

    @classmethod
    def can_open(cls, path: Path) -> bool:
        if not path.is_file() or not has_suffix(path, cls.extensions):
            return False
        profile = mcap_profile(path)
        return profile is not None and profile != "ros2"

    def __new__(cls, path: str | Path, **options: Any):  # returns the real reader instead
        try:
            from radarmap.recording.reader import McapSource
        except ImportError as exc:
            raise InputError(
                f"{path}: MCAP logs need radarmap.recording.reader.McapSource, which "
                f"could not be imported ({exc})"
            ) from None
        return McapSource(path, **options)
