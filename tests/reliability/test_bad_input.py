"""R5: bad configuration and command-line input ends in one line naming the input, exit status 2."""

from __future__ import annotations

import pytest


def _bad(tmp_path, name: str, text: str | bytes) -> str:
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return str(path)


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
