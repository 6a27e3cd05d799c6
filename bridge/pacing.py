"""Absolute-deadline pacing shared by the publisher and the replayer: errors never accumulate."""

from __future__ import annotations

import errno
import threading
import time
from collections.abc import Callable

import can

#: sleep until this long before a deadline, then spin [ns]
SPIN_WINDOW_NS = 1_000_000
#: errnos after which the interface is gone (bus-off, unplugged, down), not merely busy
FATAL_ERRNOS = frozenset({errno.ENETDOWN, errno.ENODEV, errno.ENXIO, errno.EBADF})
#: what python-can's virtual (and neoVI) bus raises on a send after its shutdown, with no errno
CLOSED_BUS_MESSAGE = "Cannot operate on a closed bus"


def interface_gone(exc: can.CanOperationError) -> bool:
    """Whether a refused send means the interface is gone or shut down, not merely busy.

    Parameters
    ----------
    exc : can.CanOperationError
        What ``bus.send`` raised.

    Returns
    -------
    bool
        True for a fatal errno (:data:`FATAL_ERRNOS`) or python-can's closed-bus error.
    """
    return exc.error_code in FATAL_ERRNOS or str(exc) == CLOSED_BUS_MESSAGE


def wait_until(
    deadline_ns: int, clock_ns: Callable[[], int], stop: threading.Event | None = None
) -> int | None:
    """Sleep until :data:`SPIN_WINDOW_NS` before ``deadline_ns`` on ``clock_ns``, then spin to it.

    Parameters
    ----------
    deadline_ns : int
        The deadline on ``clock_ns`` [ns].
    clock_ns : callable
        The clock, returning integer nanoseconds.
    stop : threading.Event or None
        Ends the wait early when set; None for none.

    Returns
    -------
    int or None
        How late the wait ended [ns], or None if ``stop`` was set meanwhile.
    """
    remaining = deadline_ns - clock_ns()
    if remaining > SPIN_WINDOW_NS:
        pause_s = (remaining - SPIN_WINDOW_NS) / 1e9
        if stop is None:
            time.sleep(pause_s)
        elif stop.wait(pause_s):
            return None
    now = clock_ns()
    while now < deadline_ns:
        now = clock_ns()
    return None if stop is not None and stop.is_set() else now - deadline_ns
