"""A bus for one process: frames sent are kept, in order, until the logger takes them as a batch.

``lgp30 run`` in fast mode hands the rig's frames to the logger through it, in batches, in the
rig's own thread: no python-can virtual bus (which deep-copies each frame into a queue), no
receive thread, no locks. A fast-mode :class:`~bridge.publisher.Publisher` puts its frames in
directly (:meth:`HandOverBus.put`, no ``can.Message``); anything else arrives through python-can's
``send``. Either way the logger gets the columns a receiver of the virtual bus would build (same
timestamps, ids, data and flags; :func:`bridge.frames.frames_from_messages`).
"""

from __future__ import annotations

import can

from bridge.frames import FrameBatch, FrameRow, frame_row, frames_from_rows


class HandOverBus(can.BusABC):
    """Keeps what is sent until :meth:`take`; receives nothing (``recv`` always times out).

    Parameters
    ----------
    channel : str
        The channel name, shown in ``channel_info``.
    """

    def __init__(self, channel: str = "handover") -> None:
        super().__init__(channel=channel)
        self.channel_info = f"hand-over {channel}"
        self._rows: list[FrameRow] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Keep ``msg`` for :meth:`take` (never blocks).

        Parameters
        ----------
        msg : can.Message
            The frame (its data past 8 bytes is cut, the DLC kept).
        timeout : float or None
            Ignored.
        """
        self._rows.append(frame_row(msg))

    def put(self, timestamp: float, arbitration_id: int, dlc: int, data: int) -> None:
        """Keep a classic 11-bit data frame for :meth:`take`, as :meth:`send` would keep its message.

        Parameters
        ----------
        timestamp : float
            The frame's timestamp [s since 1970].
        arbitration_id : int
            Its identifier.
        dlc : int
            Its data length code [byte], at most 8.
        data : int
            Its data bytes read as one little-endian integer.
        """
        self._rows.append((timestamp, arbitration_id, False, False, False, dlc, data))

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False

    def __len__(self) -> int:
        return len(self._rows)

    def take(self) -> FrameBatch:
        """The frames sent since the last call, oldest first.

        Returns
        -------
        FrameBatch
            Their columns (``t_ns = round(timestamp * 1e9)``, as for a received message).
        """
        rows, self._rows = self._rows, []
        return frames_from_rows(rows)
