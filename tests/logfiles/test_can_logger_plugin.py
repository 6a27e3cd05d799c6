"""``python -m can.logger -i virtual -c vcan0 -f x.mcap``: topic = the bus channel; a site is attached."""

from __future__ import annotations

import json
import sys
import threading

import can
import can.io.logger
import can.logger
import pytest

from daq.canio import SITE_VARIABLE, MCAPWriter
from daq.cli import main
from daq.mcapio import RecordingReader


def _log(monkeypatch, path, frames, as_messages, *extra: str) -> None:
    """can.logger's own main on a virtual bus ``vcan0`` while this test sends ``frames`` on it."""
    ready = threading.Event()
    create = can.logger.create_bus_from_namespace

    def logger_bus(namespace):
        bus = create(namespace)
        receive = bus.recv

        def recv(timeout=None):
            message = receive(timeout)
            if message is None and sent.is_set():
                raise KeyboardInterrupt  # what Ctrl-C does to can.logger's loop
            return message

        bus.recv = recv
        ready.set()
        return bus

    sent = threading.Event()

    def send() -> None:
        assert ready.wait(30)
        with can.Bus(interface="virtual", channel="vcan0", preserve_timestamps=True) as bus:
            for message in as_messages(frames):
                bus.send(message)
        sent.set()

    monkeypatch.setitem(can.io.logger.MESSAGE_WRITERS, ".mcap", MCAPWriter)
    monkeypatch.setattr(can.logger, "create_bus_from_namespace", logger_bus)
    monkeypatch.setattr(
        sys,
        "argv",
        [
            *("can.logger", "-i", "virtual", "-c", "vcan0", "-f", str(path)),
            *("--bus-kwargs", "preserve_timestamps=True", *extra),
        ],
    )
    sender = threading.Thread(target=send)
    sender.start()
    try:
        can.logger.main()
    finally:
        sender.join(30)


@pytest.mark.parametrize("how", ["keyword", "environment"])
def test_a_can_logger_recording_with_a_site_analyses_without_guessing(
    tmp_path, monkeypatch, capsys, run_frames, run_figures, as_messages, how
):
    path = tmp_path / "logged.mcap"
    if how == "environment":
        monkeypatch.setenv(SITE_VARIABLE, "26kn-15pct-12kmh")
        _log(monkeypatch, path, run_frames, as_messages)
    else:
        monkeypatch.delenv(SITE_VARIABLE, raising=False)
        _log(monkeypatch, path, run_frames, as_messages, "--site=26kn-15pct-12kmh")
    with RecordingReader(path) as reader:
        assert reader.channels == ["/can/vcan0"]
        assert {"site", "calibration"} <= set(reader.metadata)
    capsys.readouterr()
    assert main(["analyze", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert "no site set-up" not in err, err
    summary = json.loads(out)
    assert {key: summary[key] for key in run_figures} == run_figures


def test_without_a_site_the_topic_still_follows_the_bus_channel(
    tmp_path, monkeypatch, run_frames, as_messages
):
    monkeypatch.delenv(SITE_VARIABLE, raising=False)
    path = tmp_path / "plain.mcap"
    _log(monkeypatch, path, run_frames.slice(0, 200), as_messages)
    with RecordingReader(path) as reader:
        assert reader.channels == ["/can/vcan0"]
        assert "site" not in reader.metadata
        assert sum(len(batch) for batch in reader.iter_frames()) == 200


def test_an_unknown_site_is_refused_naming_it(tmp_path, monkeypatch):
    monkeypatch.setenv(SITE_VARIABLE, "no-such-scenario")
    with pytest.raises(Exception, match="no-such-scenario"):
        MCAPWriter(tmp_path / "x.mcap")
