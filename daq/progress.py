"""What a progress bar needs to know in advance: how many CAN frames a recording holds.

An MCAP's summary counts the messages of each channel (Statistics record), so the total is known
without reading the data. A file without a (readable) summary, or a python-can log, gives None:
the bar then counts without a total.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator

from mcap.reader import make_reader
from tqdm import tqdm

from bridge.frames import FrameBatch

#: Schema of the raw CAN frame channels.
FRAME_SCHEMA = "can_msgs/msg/Frame"


def recorded_frames(path: str | os.PathLike[str], topics: Iterable[str] | None = None) -> int | None:
    """Frames on the ``can_msgs/msg/Frame`` channels by the MCAP's summary.

    Parameters
    ----------
    path : str or os.PathLike
        The recording.
    topics : iterable of str, optional
        Count only these channels' topics (default: every frame channel).

    Returns
    -------
    int or None
        Frames counted, or None for a file without a (readable) summary.
    """
    wanted = None if topics is None else set(topics)
    try:
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
    except Exception:  # a damaged or foreign file has no usable summary: no total
        return None
    if summary is None or summary.statistics is None:
        return None
    counts = summary.statistics.channel_message_counts
    total = 0
    for channel_id, channel in summary.channels.items():
        schema = summary.schemas.get(channel.schema_id)
        if schema is not None and schema.name == FRAME_SCHEMA and (wanted is None or channel.topic in wanted):
            total += counts.get(channel_id, 0)
    return total


def counted(batches: Iterable[FrameBatch], total: int | None, desc: str) -> Iterator[FrameBatch]:
    """``batches`` unchanged, with a tqdm bar on stderr counting their frames.

    With ``total`` the bar shows the percentage and an ETA, without it a count and a rate.

    Parameters
    ----------
    batches : iterable of bridge.frames.FrameBatch
        The batches to pass through.
    total : int or None
        Frames expected in all, or None if unknown.
    desc : str
        The bar's label.

    Yields
    ------
    bridge.frames.FrameBatch
        Each of ``batches``, in order.
    """
    with tqdm(total=total, desc=desc, unit=" frames", unit_scale=True, file=sys.stderr, leave=False) as bar:
        for batch in batches:
            yield batch
            bar.update(len(batch))
