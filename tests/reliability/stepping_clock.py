"""A fake monotonic clock for pacing tests: deterministic, whatever else the machine is doing."""

from __future__ import annotations


class SteppingClock:
    """A monotonic clock [ns] that moves only when read (``step_ns`` a read) or slept on.

    Patch ``time.sleep`` with :meth:`sleep` and pass the clock as the ``clock_ns`` of the code under
    test: its waits then take no wall time and its lateness depends on nothing but the code.
    """

    def __init__(self, step_ns: int = 1_000) -> None:
        self.now_ns = 0
        self.step_ns = step_ns

    def __call__(self) -> int:
        self.now_ns += self.step_ns
        return self.now_ns

    def sleep(self, seconds: float) -> None:
        self.now_ns += round(seconds * 1e9)
