"""The receiver outlives a failing bus: reopen with backoff, one gap per outage; no SocketCAN needed."""

from __future__ import annotations

import errno
import socket
import time

import can
import pytest

from bridge.errors import BusError
from daq.live import checked_bus
from daq.pipeline import Sink
from daq.receiver import Backoff, Receiver
from model.errors import ParameterError


class ScriptedBus:
    """Gives ``frames`` (IDs), then raises ENETDOWN from ``recv`` if ``fails``, else times out."""

    def __init__(self, frames: list[int], fails: bool) -> None:
        self.frames = list(frames)
        self.fails = fails
        self.shut = False

    def recv(self, timeout: float | None = None) -> can.Message | None:
        if self.frames:
            return can.Message(arbitration_id=self.frames.pop(0), data=bytes(8), is_extended_id=False)
        if self.fails:
            raise can.CanOperationError("Failed to receive: Network is down", errno.ENETDOWN)
        time.sleep(0.001)
        return None

    def shutdown(self) -> None:
        self.shut = True


class Reopener:
    """Raises BusError ``refusals`` times, then opens ``bus``."""

    def __init__(self, refusals: int, bus: ScriptedBus) -> None:
        self.refusals, self.bus, self.calls = refusals, bus, 0

    def __call__(self) -> ScriptedBus:
        self.calls += 1
        if self.calls <= self.refusals:
            raise BusError("cannot open socketcan channel 'vcan0': interface is down")
        return self.bus


FAST = Backoff(first_s=0.001, factor=2.0, max_s=0.004)


def drain_until(receiver: Receiver, count: int, timeout_s: float = 5.0) -> list[int]:
    ids: list[int] = []
    deadline = time.monotonic() + timeout_s
    while len(ids) < count and time.monotonic() < deadline:
        ids += [m.arbitration_id for m in receiver.drain(wait_s=0.01)]
    return ids


def test_without_reopen_the_first_failure_ends_the_thread():
    receiver = Receiver(ScriptedBus([0x100, 0x101], fails=True)).start()
    assert drain_until(receiver, 2) == [0x100, 0x101]
    receiver.stop()
    assert not receiver.alive
    assert isinstance(receiver.error, can.CanOperationError)
    assert (receiver.reconnects, receiver.gaps) == (0, [])


def test_reopens_with_backoff_and_records_the_gap():
    first, second = ScriptedBus([0x100, 0x110], fails=True), ScriptedBus([0x120, 0x130, 0x131], fails=False)
    reopen = Reopener(refusals=3, bus=second)
    events: list[str] = []
    receiver = Receiver(first, reopen=reopen, backoff=FAST, on_event=events.append).start()
    ids = drain_until(receiver, 5)
    receiver.stop()
    assert ids == [0x100, 0x110, 0x120, 0x130, 0x131]
    assert first.shut and receiver.bus is second and receiver.error is None
    assert receiver.reconnects == 1 and reopen.calls == 4
    (gap,) = receiver.gaps
    assert gap.recovered and gap.attempts == 4 and "Network is down" in gap.reason
    assert gap.duration_s >= FAST.delay_s(0) + FAST.delay_s(1) + FAST.delay_s(2) + FAST.delay_s(3)
    assert gap.as_dict()["duration_s"] == round(gap.duration_s, 3)
    assert events[0] == "bus lost (Failed to receive: Network is down [Error Code 100]); reconnecting"
    assert events[1].startswith("bus back after ") and events[1].endswith(" s (reconnect 1)")


def test_every_outage_is_its_own_gap():
    third = ScriptedBus([0x131], fails=False)
    second = ScriptedBus([0x120], fails=True)
    buses = iter([second, third])
    receiver = Receiver(ScriptedBus([0x100], fails=True), reopen=lambda: next(buses), backoff=FAST).start()
    ids = drain_until(receiver, 3)
    receiver.stop()
    assert ids == [0x100, 0x120, 0x131]
    assert receiver.reconnects == 2 and [g.attempts for g in receiver.gaps] == [1, 1]
    assert receiver.gaps[0].end_ns <= receiver.gaps[1].start_ns


def test_stopping_during_an_outage_ends_the_gap_unrecovered():
    receiver = Receiver(
        ScriptedBus([], fails=True), reopen=Reopener(10**9, ScriptedBus([], False)), backoff=FAST
    ).start()
    time.sleep(0.1)  # many refused attempts
    receiver.stop()
    assert not receiver.alive
    (gap,) = receiver.gaps
    assert not gap.recovered and receiver.reconnects == 0 and gap.attempts >= 1


def test_backoff_doubles_up_to_its_maximum():
    backoff = Backoff()
    assert [backoff.delay_s(n) for n in range(7)] == pytest.approx([0.1, 0.2, 0.4, 0.8, 1.6, 2.0, 2.0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"first_s": 0.0}, "first_s = 0.0"),
        ({"first_s": 3.0}, "first_s = 3.0"),
        ({"factor": 0.5}, "factor = 0.5"),
    ],
)
def test_impossible_backoff_is_a_parameter_error(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Backoff(**kwargs)


class SocketBus:
    def __init__(self, sock: socket.socket) -> None:
        self.socket, self.shut = sock, False

    def shutdown(self) -> None:
        self.shut = True
        self.socket.close()


def _refused_socket() -> socket.socket:
    """A socket whose pending error (SO_ERROR) is ECONNREFUSED: a connect to a closed local port."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        port = listener.getsockname()[1]
    sock = socket.socket()
    sock.setblocking(False)
    sock.connect_ex(("127.0.0.1", port))
    time.sleep(0.05)
    return sock


def test_checked_bus_raises_the_pending_socket_error_on_one_line():
    bus = SocketBus(_refused_socket())
    with pytest.raises(BusError) as info:
        checked_bus(bus, "socketcan", "vcan0")
    assert bus.shut
    assert str(info.value) == "cannot open socketcan channel 'vcan0': [Errno 111] Connection refused"


def test_checked_bus_passes_healthy_and_socketless_buses():
    with socket.socket() as sock:
        bus = SocketBus(sock)
        assert checked_bus(bus, "socketcan", "vcan0") is bus and not bus.shut
    other = ScriptedBus([], fails=False)
    assert checked_bus(other, "virtual", "x") is other


class EventSink(Sink):
    """A pipeline sink that keeps the events and ignores the rest."""

    def __init__(self) -> None:
        self.events: list[tuple[int, str, str]] = []

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        self.events.append((t_ns, level, text))


def test_the_live_loop_records_each_gap_as_an_event(tmp_path):
    import threading

    from daq.cli._setup import calibration_for, comparison_for, site_of
    from daq.live import log_bus
    from daq.mcapio import Recorder
    from daq.pipeline import Pipeline
    from daq.sinks import RecorderSink
    from model.scenario import load_scenario

    site = site_of(load_scenario("26kn-15pct-12kmh"))
    events = EventSink()
    path = tmp_path / "gap.mcap"
    recorder = RecorderSink(Recorder(path, clock=time.monotonic_ns))
    pipeline = Pipeline(calibration_for(site, None), comparison_for(site), [events, recorder])
    first, second = ScriptedBus([0x100], fails=True), ScriptedBus([0x120], fails=False)
    receiver = log_bus(
        first, pipeline, stop=threading.Event(), duration_s=0.5, reopen=Reopener(2, second), backoff=FAST
    )
    pipeline.finish()
    assert len(receiver.gaps) == 1
    (t_ns, level, text), gap = events.events[0], receiver.gaps[0]
    assert (t_ns, level) == (gap.end_ns, "WARN") and "reconnected after 3 attempt(s)" in text

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        recorded = [
            (m.log_time, d.level, d.text)
            for _, c, m, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
            if c.topic == "/derived/Events"
        ]
    assert recorded == events.events


class KernelLikeBus:
    """SocketCAN's behaviour when the interface goes down: the error is reported once, by the first
    ``recv`` after it, and the frames queued before it stay readable (``sock_error`` clears sk_err)."""

    def __init__(self, before: list[int], queued: list[int]) -> None:
        self.before, self.queued, self.error_pending = list(before), list(queued), True

    def recv(self, timeout: float | None = None) -> can.Message | None:
        if self.before:
            ident = self.before.pop(0)
        elif self.error_pending:
            self.error_pending = False
            raise can.CanOperationError("Failed to receive: Network is down", errno.ENETDOWN)
        elif self.queued:
            ident = self.queued.pop(0)
        else:
            raise can.CanOperationError("Failed to receive: Network is down", errno.ENETDOWN)
        return can.Message(arbitration_id=ident, data=bytes(8), is_extended_id=False)

    def shutdown(self) -> None: ...


def test_frames_queued_before_a_failure_are_salvaged_before_the_bus_closes():
    failing = KernelLikeBus([0x100], queued=[0x101, 0x102, 0x103])
    receiver = Receiver(failing, reopen=lambda: ScriptedBus([0x120], fails=False), backoff=FAST).start()
    ids = drain_until(receiver, 5)
    receiver.stop()
    assert ids == [0x100, 0x101, 0x102, 0x103, 0x120]
    assert receiver.received == 5 and receiver.reconnects == 1


def test_without_reopen_the_queued_frames_are_salvaged_too():
    receiver = Receiver(KernelLikeBus([0x100], queued=[0x101, 0x102])).start()
    assert drain_until(receiver, 3) == [0x100, 0x101, 0x102]
    receiver.stop()
    assert isinstance(receiver.error, can.CanOperationError)


def test_frames_still_in_the_bus_at_the_stop_are_taken():
    bus = ScriptedBus([0x100, 0x101, 0x102], fails=False)
    receiver = Receiver(bus)
    receiver.stop()  # before the thread runs: only the salvage reads
    receiver.start().stop()
    assert [m.arbitration_id for m in receiver.drain(wait_s=0.0)] == [0x100, 0x101, 0x102]
    assert not receiver.alive


def test_a_negative_salvage_time_is_a_parameter_error():
    with pytest.raises(ParameterError, match="salvage_s = -1"):
        Receiver(ScriptedBus([], fails=False), salvage_s=-1)
