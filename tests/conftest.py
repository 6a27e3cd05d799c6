"""Fixtures shared across the suite: frames of the emulated rig, captured without a bus."""

from __future__ import annotations

import dataclasses
import signal
import sys
from collections.abc import Callable
from pathlib import Path

import can
import pytest

from bridge.publisher import Publisher
from bridge.rig import Rig
from daq.native import stale_modules
from model.scenario import load_scenario

# tests/reliability/reliability_harness.py (fuzzers and the cantools reference classification) and
# lgp30_cli.py (the installed command) are
# shared by the reliability and decoder tests and by bench/reliability_campaign.py
sys.path.insert(0, str(Path(__file__).resolve().parent / "reliability"))

# Run as a background job (nohup, ``cmd &`` in a script, some CI runners) this process starts with
# SIGINT ignored, and every child would inherit that: the tests that stop a child with Ctrl-C's
# signal (python -m can.logger, the rerun viewer) would wait on a child that cannot hear it. A
# handler is not inherited across exec, so with one here each child starts with the default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_sessionstart(session: pytest.Session) -> None:
    """Refuse to test compiled modules built from an older source (an edit since ``pip install -e .``)."""
    stale = stale_modules()
    if stale:
        pytest.exit(
            f"compiled modules older than their source: {', '.join(stale)}; rebuild them with"
            " `pip install -e .` (or install with LGP30_PURE_PYTHON=1 to work on them uncompiled)",
            returncode=4,
        )


#: simulated time zero of the captured runs (as ``lgp30 run`` in fast mode)
EPOCH_NS = 1_230_768_000 * 10**9


class ListBus(can.BusABC):
    """A bus that keeps what is sent and receives nothing."""

    def __init__(self) -> None:
        super().__init__(channel="list")
        self.sent: list[can.Message] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.sent.append(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False


def _emulate(seconds: float, scenario_name: str = "26kn-15pct-12kmh", **changes: object) -> list[can.Message]:
    """Frames of ``seconds`` of a fast-mode run of ``scenario_name`` (fields replaced by ``changes``)."""
    scenario = dataclasses.replace(load_scenario(scenario_name), **changes)
    bus = ListBus()
    rig = Rig(scenario, Publisher(bus, realtime=False, epoch_ns=EPOCH_NS))
    while rig.t_ns < seconds * 1e9 and not rig.done:
        rig.step()
    bus.shutdown()
    return bus.sent


@pytest.fixture(scope="session")
def emulate() -> Callable[..., list[can.Message]]:
    """``emulate(seconds, scenario_name="26kn-15pct-12kmh", **scenario_changes) -> [can.Message]``."""
    return _emulate
