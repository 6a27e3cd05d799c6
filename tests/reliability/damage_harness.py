"""Damage of a shipped recording: its raw-frame chunks located and swapped.

Shared by ``tests/daq/test_analyze_damaged.py`` and ``bench/trust_damage.py``.
"""

from __future__ import annotations

import io
from pathlib import Path

from mcap.reader import make_reader

#: the shipped recording that is damaged (beside it, ``.json``: its ``lgp30 analyze --json`` summary)
SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"

Span = tuple[int, int]


def frame_chunk_spans(data: bytes) -> list[Span]:
    """(start, end) of each raw-frame chunk with its Message Index records, in file order."""
    summary = make_reader(io.BytesIO(data)).get_summary()
    frames = next(c.id for c in summary.channels.values() if c.topic.startswith("/can/"))
    return sorted(
        (c.chunk_start_offset, c.chunk_start_offset + c.chunk_length + c.message_index_length)
        for c in summary.chunk_indexes
        if frames in c.message_index_offsets
    )


def swapped(data: bytes, first: Span, second: Span) -> bytes:
    """``data`` with the bytes of span ``first`` and the later span ``second`` exchanged."""
    (a0, a1), (b0, b1) = first, second
    return data[:a0] + data[b0:b1] + data[a1:b0] + data[a0:a1] + data[b1:]
