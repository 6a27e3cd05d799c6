"""Modes and the --rerun option: errors a user can cause, spawn without a display, serve on localhost."""

from __future__ import annotations

import argparse
import socket
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import daq.cli
from daq.dashboard import (
    MODES,
    Dashboard,
    DashboardError,
    add_rerun_arguments,
    dashboard_from_args,
    parse_rerun_option,
)
from model.errors import Lgp30Error, ParameterError

PROC_TCP = Path("/proc/net/tcp")
LISTEN = "0A"


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_rerun_arguments(parser)
    return parser.parse_args(argv)


def test_default_is_off() -> None:
    assert parse_rerun_option(parse([]).rerun) == ("off", None)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--rerun", "spawn"], ("spawn", None)),
        (["--rerun", "serve"], ("serve", None)),
        (["--rerun", "save", "out/run.rrd"], ("save", "out/run.rrd")),
    ],
)
def test_modes_parse(argv: list[str], expected: tuple[str, str | None]) -> None:
    assert parse_rerun_option(parse(argv).rerun) == expected


def test_save_without_path_uses_the_default_or_fails() -> None:
    assert parse_rerun_option(["save"], "runs/a.rrd") == ("save", "runs/a.rrd")
    with pytest.raises(ParameterError, match="save: needs a PATH"):
        parse_rerun_option(["save"])
    with pytest.raises(ParameterError, match="save: needs a PATH"):
        Dashboard("save")


@given(st.text(min_size=1).filter(lambda word: word not in MODES))
def test_unknown_mode_names_the_value(word: str) -> None:
    with pytest.raises(ParameterError) as info:
        parse_rerun_option([word])
    assert repr(word) in str(info.value)


@given(st.sampled_from(["spawn", "serve", "off"]), st.text(min_size=1))
def test_a_path_after_a_mode_without_one_is_refused(mode: str, extra: str) -> None:
    with pytest.raises(ParameterError, match=f"--rerun {mode}: takes no PATH"):
        parse_rerun_option([mode, extra])


def test_unknown_mode_is_refused_by_the_dashboard_too() -> None:
    with pytest.raises(ParameterError, match="'record'"):
        Dashboard("record")


def test_dashboard_from_args_saves_to_the_default_path_and_says_where(tmp_path: Path, capsys) -> None:
    path = tmp_path / "run.rrd"
    dashboard = dashboard_from_args(parse(["--rerun", "save"]), path)
    dashboard.close()
    assert dashboard.mode == "save" and path.stat().st_size > 0
    assert f"rerun: dashboard saved to {path}" in capsys.readouterr().err


def test_signal_of_unequal_lengths_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"shapes \(3,\) and \(2,\)"):
        Dashboard("off").log_signal("/signals/x", np.arange(3), np.zeros(2))


def test_unknown_event_level_is_refused() -> None:
    with pytest.raises(ParameterError, match="'LOUD'"):
        Dashboard("off").log_event(0, "note", "LOUD")


def no_display(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "platform", "linux")
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(var, raising=False)


def test_spawn_without_a_display_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch) -> None:
    no_display(monkeypatch)
    with pytest.raises(DashboardError) as info:
        Dashboard("spawn")
    assert isinstance(info.value, Lgp30Error)
    assert "\n" not in str(info.value) and "no display" in str(info.value)


def test_cli_reports_spawn_failure_on_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def run(args: argparse.Namespace) -> int:
        dashboard_from_args(args).close()
        return 0

    command = types.SimpleNamespace(
        NAME="show", HELP="a dashboard", add_arguments=add_rerun_arguments, run=run
    )
    monkeypatch.setattr(daq.cli, "_subcommands", lambda: [command])
    no_display(monkeypatch)
    assert daq.cli.main(["show", "--rerun", "spawn"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("lgp30 show: error: --rerun spawn: no display")
    assert "Traceback" not in err


def listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses (dotted) with a listening TCP socket on ``port``, from /proc/net/tcp."""
    found = set()
    for line in PROC_TCP.read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, port_hex = local.split(":")
        if state == LISTEN and int(port_hex, 16) == port:
            found.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
    return found


@pytest.mark.skipif(not PROC_TCP.exists(), reason="reads listening sockets from Linux /proc/net/tcp")
def test_serve_listens_on_localhost_only_and_stops(capsys: pytest.CaptureFixture[str]) -> None:
    dashboard = Dashboard("serve", grpc_port=0, web_port=0)
    try:
        server = dashboard._server
        assert server is not None
        assert listening_addresses(server.grpc_port) == {"127.0.0.1"}
        assert listening_addresses(server.web_port) == {"127.0.0.1"}
        assert dashboard.url == server.web_url and dashboard.url.startswith(
            f"http://127.0.0.1:{server.web_port}/"
        )
        assert dashboard.url in capsys.readouterr().err
        dashboard.log_event(0, "served")
    finally:
        dashboard.close()
    assert listening_addresses(server.grpc_port) == set()
    assert server.pid is None


def test_serve_refuses_a_host_name() -> None:
    with pytest.raises(ParameterError, match="'localhost'"):
        Dashboard("serve", bind="localhost")


def test_save_into_a_missing_folder_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(DashboardError, match="cannot write") as info:
        Dashboard("save", tmp_path / "missing" / "run.rrd")
    assert "\n" not in str(info.value)


def test_analyze_takes_its_file_after_rerun_save_path(tmp_path: Path, capsys) -> None:
    """argparse hands every word after ``--rerun`` to it; the FILE after ``save PATH`` is still the file."""
    recording = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"
    rrd = tmp_path / "x.rrd"
    assert daq.cli.main(["analyze", "--rerun", "save", str(rrd), str(recording), "--json"]) == 0
    assert rrd.stat().st_size > 0
    assert daq.cli.main(["analyze", "--rerun", "off"]) == 2
    assert "FILE (the recording to analyse) is required" in capsys.readouterr().err
