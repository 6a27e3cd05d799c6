"""The shared bus options of the subcommands (``daq/cli/_bus.py``)."""

from __future__ import annotations

import argparse

import can
import pytest

from bridge.errors import BusError
from daq.cli._bus import add_bus_arguments, bus_from_args, bus_kwarg


def _parse(argv: list[str], default_interface: str = "virtual") -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_bus_arguments(parser, default_interface=default_interface)
    return parser.parse_args(argv)


def test_defaults_open_the_embedded_virtual_bus():
    with bus_from_args(_parse([])) as bus:
        assert bus.channel_info == "Virtual bus channel lgp30"


def test_options_reach_the_bus():
    with bus_from_args(
        _parse(["-i", "virtual", "-c", "hil", "-b", "250000", "--bus-kwargs", "receive_own_messages=True"])
    ) as bus:
        assert bus.channel_info == "Virtual bus channel hil"
        assert bus.receive_own_messages is True


def test_bus_config_fills_only_what_the_command_line_leaves_out(tmp_path):
    path = tmp_path / "bus.ini"
    path.write_text("[default]\ninterface = virtual\nchannel = fromfile\nreceive_own_messages = true\n")
    with bus_from_args(_parse(["--bus-config", str(path)], default_interface="socketcan")) as bus:
        assert bus.channel_info == "Virtual bus channel fromfile"
        assert bus.receive_own_messages is True
    with bus_from_args(_parse(["--bus-config", str(path), "-c", "cli"])) as bus:
        assert bus.channel_info == "Virtual bus channel cli"


def test_default_interface_is_per_subcommand():
    with pytest.raises(BusError, match="socketcan' needs a channel"):
        bus_from_args(_parse([], default_interface="socketcan"))


def test_bus_kwargs_values_are_cast():
    args = _parse(["--bus-kwargs", "a=1", "--bus-kwargs", "b=2.5", "--bus-kwargs", "c=True"])
    assert args.bus_kwargs == [("a", 1), ("b", 2.5), ("c", True)]
    assert [bus_kwarg(text) for text in ("d=name", " e = x ")] == [("d", "name"), ("e", "x")]
    with pytest.raises(argparse.ArgumentTypeError, match="'novalue' is not KEY=VALUE"):
        bus_kwarg("novalue")


def test_bus_kwargs_take_one_value_so_a_positional_argument_follows():
    parser = argparse.ArgumentParser()
    parser.add_argument("file")
    add_bus_arguments(parser)
    args = parser.parse_args(["--bus-kwargs", "a=1", "run.mcap"])
    assert (args.file, args.bus_kwargs) == ("run.mcap", [("a", 1)])


def test_unknown_interface_from_the_command_line():
    with pytest.raises(BusError, match="unknown interface 'bogus'"):
        bus_from_args(_parse(["-i", "bogus"]))


def test_unknown_interface_from_bus_config(tmp_path):
    path = tmp_path / "bus.ini"
    path.write_text("[default]\ninterface = warp-drive\n")
    with pytest.raises(BusError, match="unknown interface 'warp-drive'"):
        bus_from_args(_parse(["--bus-config", str(path)]))


def test_python_cans_other_options_reach_the_bus(monkeypatch):
    seen: dict[str, object] = {}
    monkeypatch.setattr(can, "Bus", lambda **config: seen.update(config) or "the bus")
    assert bus_from_args(_parse(["-b", "250000", "--fd", "--data-bitrate", "2000000"])) == "the bus"
    assert {key: seen[key] for key in ("interface", "channel", "bitrate", "fd", "data_bitrate")} == {
        "interface": "virtual",
        "channel": "lgp30",
        "bitrate": 250000,
        "fd": True,
        "data_bitrate": 2000000,
    }
    assert seen["ignore_config"] is True and seen["preserve_timestamps"] is True


def test_a_bus_that_cannot_open_is_one_bus_error(monkeypatch):
    def refuse(**config):
        raise can.CanInitializationError(f"no adapter for channel {config['channel']}")

    monkeypatch.setattr(can, "Bus", refuse)
    with pytest.raises(BusError, match=r"^cannot open virtual channel 'x': no adapter for channel x$"):
        bus_from_args(_parse(["-c", "x"]))


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--data-bitrate", "-1"], "argument --data-bitrate: '-1': must be >= 1000 bit/s"),
        (["--bus-kwargs", "novalue"], "argument --bus-kwargs: 'novalue' is not KEY=VALUE"),
        (["--timing", "f_clock=8000000"], "unrecognized arguments: --timing"),
    ],
)
def test_bad_bus_options_are_usage_errors(capsys, argv, named):
    with pytest.raises(SystemExit) as stopped:
        _parse(argv)
    assert stopped.value.code == 2 and named in capsys.readouterr().err
