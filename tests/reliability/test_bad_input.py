"""R5: bad configuration and command-line input ends in one line naming the input, exit status 2."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

CALIBRATION = (Path(__file__).resolve().parents[2] / "daq" / "calibration.toml").read_text(encoding="utf-8")


def _bad(tmp_path, name: str, text: str | bytes) -> str:
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return str(path)


def _calibration(tmp_path, name: str, old: str, new: str) -> str:
    assert old in CALIBRATION
    return _bad(tmp_path, name, CALIBRATION.replace(old, new))


def _fifo(tmp_path) -> str:
    os.mkfifo(tmp_path / "fifo.toml")
    return str(tmp_path / "fifo.toml")


def _zero(tmp_path) -> str:
    (tmp_path / "zero.toml").symlink_to("/dev/zero")
    return str(tmp_path / "zero.toml")


def _run(scenario: str) -> list[str]:
    return ["run", "--scenario", scenario, "--no-record"]


CASES = {
    "unknown scenario": (lambda p: ["run", "--scenario", "no-such-run", "--no-record"], "no-such-run"),
    "malformed toml": (
        lambda p: ["run", "--scenario", _bad(p, "broken.toml", "load_kn = = 3\n"), "--no-record"],
        "broken.toml",
    ),
    "impossible load": (
        lambda p: ["run", "--scenario", _bad(p, "heavy.toml", "load_kn = -26.0\n"), "--no-record"],
        "load_kn",
    ),
    "unknown fault": (
        lambda p: [
            "run",
            "--scenario",
            _bad(
                p, "fault.toml", '[[faults]]\ntarget = "radar"\nfault = "melt"\nstart_s = 1.0\nend_s = 2.0\n'
            ),
            "--no-record",
        ],
        "melt",
    ),
    "missing scenario file": (
        lambda p: ["run", "--scenario", str(p / "absent.toml"), "--no-record"],
        "absent.toml",
    ),
    "unreadable scenario file": (
        lambda p: ["run", "--scenario", _bad(p, "binary.toml", b"\xff\xfe\x00 not utf-8"), "--no-record"],
        "binary.toml",
    ),
    "negative distance": (lambda p: ["run", "--distance", "-5", "--no-record"], "distance"),
    "bad calibration file": (
        lambda p: ["run", "--calibration", _bad(p, "cal.toml", "[windows]\nperiod_s = -1\n"), "--no-record"],
        "cal.toml",
    ),
    "missing calibration file": (
        lambda p: ["run", "--calibration", str(p / "nocal.toml"), "--no-record"],
        "nocal.toml",
    ),
    "unknown interface": (
        lambda p: ["log", "-i", "warp-drive", "--no-record", "--duration", "1"],
        "warp-drive",
    ),
    "bad bus kwargs": (
        lambda p: ["log", "--bus-kwargs", "nonsense", "--no-record", "--duration", "1"],
        "nonsense",
    ),
    "deep nesting": (lambda p: _run(_bad(p, "deep.toml", "x = " + "[" * 5000 + "]" * 5000)), "deep.toml"),
    "FIFO scenario": (lambda p: _run(_fifo(p)), "fifo.toml"),
    "symlink to /dev/zero": (lambda p: _run(_zero(p)), "zero.toml"),
    "time 1e300": (
        lambda p: _run(_bad(p, "long.toml", "max_duration_s = 1e300\n")),
        "max_duration_s = 1e+300",
    ),
    "time inf": (lambda p: _run(_bad(p, "inf.toml", "max_duration_s = inf\n")), "max_duration_s = inf"),
    "fault time inf": (
        lambda p: _run(
            _bad(p, "f.toml", '[[faults]]\ntarget = "can"\nfault = "bus_off"\nstart_s = inf\nend_s = inf\n')
        ),
        "faults[0].start_s = inf",
    ),
    "physics rate 1e9": (
        lambda p: _run(_bad(p, "rate.toml", "physics_rate_hz = 1000000000\n")),
        "physics_rate_hz = 1000000000",
    ),
    "string for a number": (lambda p: _run(_bad(p, "str.toml", 'load_kn = "26"\n')), "load_kn = '26'"),
    "calibration adc_bits 0": (
        lambda p: [
            "run",
            "--calibration",
            _calibration(p, "c0.toml", "adc_bits = 24", "adc_bits = 0"),
            "--no-record",
        ],
        "torque.adc_bits = 0",
    ),
    "calibration adc_bits 1000": (
        lambda p: [
            "run",
            "--calibration",
            _calibration(p, "c1.toml", "adc_bits = 24", "adc_bits = 1000"),
            "--no-record",
        ],
        "torque.adc_bits = 1000",
    ),
    "calibration 1e-300": (
        lambda p: [
            "run",
            "--calibration",
            _calibration(p, "c2.toml", "pulses_per_m = 129.2007", "pulses_per_m = 1e-300"),
            "--no-record",
        ],
        "radar.pulses_per_m = 1e-300",
    ),
    "k3gn send_wait_s nan": (
        lambda p: ["k3gn", "--config", _bad(p, "k.toml", "[comms]\nsend_wait_s = nan\n")],
        "comms.send_wait_s = nan",
    ),
    "model --seed -1": (lambda p: ["model", "--seed", "-1"], "--seed: '-1'"),
    "emulate --duration 1e308": (lambda p: ["emulate", "--duration", "1e308"], "--duration: '1e308'"),
    "model --load-kn inf": (lambda p: ["model", "--load-kn", "inf"], "--load-kn: 'inf'"),
    "model --load-kn 1e9": (lambda p: ["model", "--load-kn", "1e9"], "--load-kn: '1e9'"),
    "model --deflection-m 0.6": (lambda p: ["model", "--deflection-m", "0.6"], "--deflection-m: '0.6'"),
    "replay -b -500": (lambda p: ["replay", str(p / "x.mcap"), "-b", "-500"], "-b/--bitrate: '-500'"),
    "replay --rate 1 --max": (
        lambda p: ["replay", str(p / "x.mcap"), "--rate", "1", "--max"],
        "--max: not allowed with argument --rate",
    ),
    "missing bus config": (
        lambda p: ["log", "--bus-config", str(p / "nobus.ini"), "--no-record", "--duration", "1"],
        "nobus.ini",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_naming_it_with_status_2(tmp_path, lgp30, case):
    argv, name = CASES[case]
    done = lgp30(*argv(tmp_path))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and name in lines[0], done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
