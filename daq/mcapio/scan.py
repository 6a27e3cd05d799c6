"""Split a records region (a chunk's records, or a run of top-level records) into runs.

A run is a sequence of consecutive records with the same opcode, the same length and, for Message
records, the same channel: a writer that packs batches (this one) produces a few long runs per
chunk, and a run is decoded as one numpy array. Runs are found with a galloping check over a
strided view, so the cost is linear in the number of records whatever the interleaving; a region
that is a whole number of records of the first one's size is checked in one probe first.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from daq.mcapio import records as rec

_FIRST_PROBE = 64


@dataclass(frozen=True)
class Run:
    """``count`` records of ``opcode`` at ``offset``, each ``stride`` bytes (9-byte prefix included).

    Parameters
    ----------
    opcode : int
        The records' opcode.
    offset : int
        Where the first record starts in the region [bytes].
    stride : int
        Size of each record, opcode and length prefix included [bytes].
    count : int
        Number of records.
    channel_id : int, default 0
        Channel of Message records (0 for other records).
    """

    opcode: int
    offset: int
    stride: int
    count: int
    channel_id: int = 0


@dataclass(frozen=True)
class Tail:
    """Bytes at ``offset`` that are no complete record (a damaged or cut region).

    Parameters
    ----------
    offset : int
        Where the bytes start in the region [bytes].
    why : str
        Why they are no record.
    """

    offset: int
    why: str


@functools.lru_cache(maxsize=256)
def _probe_dtype(stride: int) -> np.dtype:
    """Opcode, length and channel of records ``stride`` bytes apart."""
    return np.dtype(
        {
            "names": ["op", "length", "channel"],
            "formats": ["u1", "<u8", "<u2"],
            "offsets": [0, 1, 9],
            "itemsize": stride,
        }
    )


def _run_length(buffer: np.ndarray, offset: int, stride: int, opcode: int, channel_id: int) -> int:
    """How many records from ``offset`` repeat the first one's opcode, length and channel."""
    rows_left = (buffer.size - offset) // stride
    probe_dtype = _probe_dtype(stride)
    # a region of whole records of this stride is likely one run (a chunk of one channel): one probe
    whole = (buffer.size - offset) % stride == 0
    count, probe = 1, rows_left if whole else _FIRST_PROBE
    while count < rows_left:
        size = min(probe, rows_left - count)
        rows = np.frombuffer(buffer, probe_dtype, size, offset + count * stride)
        same = (rows["op"] == opcode) & (rows["length"] == stride - 9)
        if opcode == rec.MESSAGE:
            same &= rows["channel"] == channel_id
        if not same.all():
            return count + int(np.argmin(same))
        count += size
        probe *= 2
    return count


def runs(buffer: np.ndarray, max_record: int) -> Iterator[Run | Tail]:
    """Runs of a records region in order; a :class:`Tail` ends the iteration if bytes are left.

    Parameters
    ----------
    buffer : numpy.ndarray
        The region, uint8.
    max_record : int
        Longest record length believed [bytes]; a longer one makes a :class:`Tail`.

    Yields
    ------
    Run or Tail
        The next run, or the tail that ends the region.
    """
    position, size = 0, buffer.size
    while position < size:
        if size - position < 9:
            yield Tail(position, f"{size - position} bytes, too short for a record header")
            return
        opcode = int(buffer[position])
        length = int(buffer[position + 1 : position + 9].view("<u8")[0])
        if length > size - position - 9 or length > max_record:
            yield Tail(position, f"record length {length} runs past the end ({size - position - 9} left)")
            return
        stride = 9 + length
        channel_id = 0
        if opcode == rec.MESSAGE:
            if length < 22:
                yield Tail(position, f"Message record of {length} bytes, shorter than its header")
                return
            channel_id = int(buffer[position + 9 : position + 11].view("<u2")[0])
        count = _run_length(buffer, position, stride, opcode, channel_id)
        yield Run(opcode, position, stride, count, channel_id)
        position += count * stride
