"""One worker process for work the live logger must not wait for (its identification's refits).

The worker is forked from a fork server (a clean process, without the logger's threads), ignores
Ctrl-C (the logger handles it and then closes the worker) and runs its tasks one at a time in the
order they were submitted: a chain of tasks (each refit warm-started from the one before) gives the
results it would give in the calling process.
"""

from __future__ import annotations

import multiprocessing
import signal
import sys
from concurrent.futures import ProcessPoolExecutor


def _ignore_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def single_worker() -> ProcessPoolExecutor:
    """A pool of one worker process, started before it is returned.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
        The pool; ``shutdown()`` it when done.
    """
    pool = ProcessPoolExecutor(
        1, mp_context=multiprocessing.get_context("forkserver"), initializer=_ignore_interrupts
    )
    pool.submit(int).result()  # the worker is up before the caller goes on
    return pool


def single_worker_or_none(work: str) -> ProcessPoolExecutor | None:
    """:func:`single_worker`, or None (said once on stderr) where no worker process can start.

    The fork server needs a Unix socket in the temporary directory; where that cannot be made (a
    file system without sockets, a path too long for one), ``work`` is done in this process.

    Parameters
    ----------
    work : str
        What the worker would do, for the message (e.g. ``"refits"``).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor or None
        The pool, or None.
    """
    try:
        return single_worker()
    except (OSError, RuntimeError) as exc:  # RuntimeError: BrokenProcessPool, the worker died at once
        reason = " ".join(str(exc).split()) or type(exc).__name__
        text = f"{work} made in this process, no worker could start ({reason})"
        print(f"lgp30: warning: {text}", file=sys.stderr)
        return None
