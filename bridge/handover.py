"""A bus for one process: frames sent are kept, in order, until the logger takes them.

``lgp30 run`` in fast mode hands the rig's frames to the logger through it, in batches, in the
rig's own thread: no python-can virtual bus (which deep-copies each frame into a queue), no
receive thread, no locks. The frames are the very messages the publisher built, so the logger
sees what a receiver of the virtual bus would (same timestamps, ids, data and flags).
"""

from __future__ import annotations

import can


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
        self._sent: list[can.Message] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Keep ``msg`` for :meth:`take` (never blocks).

        Parameters
        ----------
        msg : can.Message
            The frame, kept as is (not copied).
        timeout : float or None
            Ignored.
        """
        self._sent.append(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False

    def __len__(self) -> int:
        return len(self._sent)

    def take(self) -> list[can.Message]:
        """The frames sent since the last call, oldest first.

        Returns
        -------
        list of can.Message
            The frames, the very messages sent.
        """
        out, self._sent = self._sent, []
        return out
