"""A bus for one process: frames sent are kept, in order, until the logger takes them as a batch.

``lgp30 run`` in fast mode hands the rig's frames to the logger through it, in batches, in the
rig's own thread: no python-can virtual bus (which deep-copies each frame into a queue), no
receive thread, no locks. A fast-mode :class:`~bridge.publisher.Publisher` puts its readings into
:attr:`HandOverBus.frames` directly (no ``can.Message``, packed a message at a time when taken);
anything else arrives through python-can's ``send``. Either way the logger gets the columns a
receiver of the virtual bus would build (same timestamps, ids, data and flags;
:func:`bridge.frames.frames_from_messages`).
"""

from __future__ import annotations

import can

from bridge.errors import EncodeError
from bridge.frame_store import FrameStore
from bridge.frames import FrameBatch, frame_row


class HandOverBus(can.BusABC):
    """Keeps what is sent until :meth:`take`; receives nothing (``recv`` always times out).

    Parameters
    ----------
    channel : str
        The channel name, shown in ``channel_info``.

    Attributes
    ----------
    frames : FrameStore
        The frames kept.
    """

    def __init__(self, channel: str = "handover") -> None:
        super().__init__(channel=channel)
        self.channel_info = f"hand-over {channel}"
        self.frames = FrameStore()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Keep ``msg`` for :meth:`take` (never blocks).

        Parameters
        ----------
        msg : can.Message
            The frame (its data past 8 bytes is cut, the DLC kept).
        timeout : float or None
            Ignored.
        """
        self.frames.add_row(frame_row(msg))

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False

    def __len__(self) -> int:
        return self.frames.count

    def take(self) -> FrameBatch:
        """The frames sent since the last call, oldest first, up to one that cannot be encoded.

        Returns
        -------
        FrameBatch
            Their columns (``t_ns = round(timestamp * 1e9)``, as for a received message).
        """
        return self.frames.take()

    @property
    def refused(self) -> EncodeError | None:
        """Why the last :meth:`take` stopped early: a frame's values cannot be encoded (the frames
        from that one on are dropped); None if it did not."""
        return self.frames.refused
