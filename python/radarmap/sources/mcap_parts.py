"""Which chunks of an MCAP log part k of n reads (tile-parallel mapping,
docs/scaling.md): a part owns a contiguous run of chunks and decodes only those,
plus the few chunks that hold what its records need from elsewhere — the
configuration, the laser parameters in force, and the poses that bracket its
first and last record.

It relies on the log's chunk index (the summary a finished log ends with) and
asks of it what radarmap's writer gives: every message inside a chunk, chunks in
time order without overlap, a message index per chunk (which channels it holds)
and pose messages stamped with their log time. A log without a usable index
(cut off, written without chunks or message indexes, chunks overlapping in time)
gets no plan, and every part then reads the whole log and keeps its share of the
messages (the slower way, with the same records).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from radarmap.recording import topics as T
from radarmap.sources.base import slice_bounds

CONTEXT_TOPICS = (T.CONFIG, T.RUN_INFO)  # every chunk holding one is read by every part
POSE_TOPICS = (T.POSE_2D, T.POSE, T.POSE_ODOM_2D)  # the tracks records can carry


@dataclass(frozen=True)
class ChunkPlan:
    """Part k of n: `own` chunk ordinals [lo, hi) (in file order) whose records it
    yields; `load` the ordinals it decodes. Per pose topic: `pose_window`, the
    ordinals [first, last] whose poses of that topic the part's track holds (the
    nearest chunk with that topic below the part, its own, the nearest above: every
    such pose in that span), and `pose_bound`, whether chunks with that topic lie
    beyond the window below / above (a record outside the window's poses then needs
    the whole track)."""

    own: tuple[int, int]
    load: frozenset[int]
    n_chunks: int
    channels: dict[int, Any]
    schemas: dict[int, Any]
    pose_window: dict[str, tuple[int, int]]
    pose_bound: dict[str, tuple[bool, bool]]
    skip: frozenset[int]  # channels no record of a part reads (transforms, Foxglove copies of the 2-D poses)
    spans: dict[int, tuple[int, int]]  # loaded ordinal → (byte offset, length) of its Chunk record


def _summary(path: Path) -> Any | None:
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            return make_reader(f).get_summary()
    except Exception:  # no footer, a cut-off or odd file: no plan, read it whole
        return None


MESSAGE_INDEX_HEAD = 15  # bytes of a MessageIndex record before its entries: opcode, length, channel id, entries length
MESSAGE_INDEX_ENTRY = 16  # log time and offset of one message


def _usable(summary: Any, index: list[Any]) -> bool:
    """Every message is in an indexed chunk (the message indexes count the statistics'
    messages), the chunks are in time order without overlap, and each says its channels,
    all of them in the summary."""
    st = summary.statistics
    if not index or st is None or st.chunk_count != len(index) or any(not c.message_index_offsets for c in index):
        return False
    if any(cid not in summary.channels for c in index for cid in c.message_index_offsets):
        return False  # channels written only inside chunks (repeat_channels off): the plan cannot name them
    indexed = sum((c.message_index_length - MESSAGE_INDEX_HEAD * len(c.message_index_offsets)) // MESSAGE_INDEX_ENTRY
                  for c in index)
    if indexed != st.message_count:  # messages outside chunks, or indexes missing
        return False
    return all(a.chunk_start_offset < b.chunk_start_offset and a.message_end_time <= b.message_start_time
               for a, b in zip(index, index[1:]))


def plan_part(path: Path, k: int, n: int) -> ChunkPlan | None:
    """The chunks part k of n reads, or None when the log's chunk index cannot say."""
    summary = _summary(path)
    if summary is None:
        return None
    index = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    if not _usable(summary, index):
        return None
    lo, hi = slice_bounds(len(index), k, n)
    ids_of: dict[str, set[int]] = {}
    for cid, ch in summary.channels.items():
        ids_of.setdefault(ch.topic, set()).add(cid)

    def holding(topic: str) -> list[int]:
        ids = ids_of.get(topic, set())
        return [i for i, c in enumerate(index) if ids & c.message_index_offsets.keys()]

    load = set(range(lo, hi))
    for topic in CONTEXT_TOPICS:
        load.update(holding(topic))
    before = [i for i in holding(T.LASER_PARAMS) if i < lo]
    load.update(before[-1:])  # the laser parameters in force at the part's start
    window: dict[str, tuple[int, int]] = {}
    bound: dict[str, tuple[bool, bool]] = {}
    for topic in POSE_TOPICS:
        chunks = holding(topic)
        below = [i for i in chunks if i < lo]
        above = [i for i in chunks if i >= hi]
        load.update(below[-1:] + above[:1])  # the nearest chunks with that pose on either side
        window[topic] = (below[-1] if below else 0, above[0] if above else len(index) - 1)
        bound[topic] = (len(below) > 1, len(above) > 1)
    unread = {T.TF, T.POSE_ODOM} | ({T.POSE} if holding(T.POSE_2D) else set())
    skip = frozenset(cid for topic in unread for cid in ids_of.get(topic, ()))
    return ChunkPlan(own=(lo, hi), load=frozenset(load), n_chunks=len(index), channels=dict(summary.channels),
                     schemas=dict(summary.schemas), pose_window=window, pose_bound=bound, skip=skip,
                     spans={i: (index[i].chunk_start_offset, index[i].chunk_length) for i in sorted(load)})
