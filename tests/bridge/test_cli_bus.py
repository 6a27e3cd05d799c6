"""The shared bus options of the subcommands (``daq/cli/_bus.py``)."""

from __future__ import annotations

import argparse

import pytest

from bridge.errors import BusError
from daq.cli._bus import add_bus_arguments, bus_from_args, parse_bus_kwargs
from model.errors import ParameterError


def _parse(argv: list[str], default_interface: str = "virtual") -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_bus_arguments(parser, default_interface=default_interface)
    return parser.parse_args(argv)


def test_defaults_open_the_embedded_virtual_bus():
    bus = bus_from_args(_parse([]))
    try:
        assert bus.channel_info == "Virtual bus channel lgp30"
    finally:
        bus.shutdown()


def test_options_reach_the_bus():
    bus = bus_from_args(
        _parse(["-i", "virtual", "-c", "hil", "-b", "250000", "--bus-kwargs", "receive_own_messages=True"])
    )
    try:
        assert bus.channel_info == "Virtual bus channel hil"
        assert bus.receive_own_messages is True
    finally:
        bus.shutdown()


def test_bus_config_fills_only_what_the_command_line_leaves_out(tmp_path):
    path = tmp_path / "bus.ini"
    path.write_text("[default]\ninterface = virtual\nchannel = fromfile\nreceive_own_messages = true\n")
    bus = bus_from_args(_parse(["--bus-config", str(path)], default_interface="socketcan"))
    try:
        assert bus.channel_info == "Virtual bus channel fromfile"
        assert bus.receive_own_messages is True
    finally:
        bus.shutdown()
    bus = bus_from_args(_parse(["--bus-config", str(path), "-c", "cli"]))
    try:
        assert bus.channel_info == "Virtual bus channel cli"
    finally:
        bus.shutdown()


def test_default_interface_is_per_subcommand():
    with pytest.raises(BusError, match="socketcan' needs a channel"):
        bus_from_args(_parse([], default_interface="socketcan"))


def test_bus_kwargs_values_are_cast():
    assert parse_bus_kwargs(["a=1", "b=2.5", "c=True", "d=name", " e = x "]) == {
        "a": 1,
        "b": 2.5,
        "c": True,
        "d": "name",
        "e": "x",
    }
    with pytest.raises(ParameterError, match="'novalue' is not KEY=VALUE"):
        parse_bus_kwargs(["novalue"])


def test_unknown_interface_from_the_command_line():
    with pytest.raises(BusError, match="unknown interface 'bogus'"):
        bus_from_args(_parse(["-i", "bogus"]))
