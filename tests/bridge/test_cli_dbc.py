"""``lgp30 dbc``: the DBC text, ``-o FILE``, and the catalogue table (golden output)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import cantools
from lgp30_cli import LGP30

from bridge.dbc import dbc_text
from daq.cli import main

DATA = Path(__file__).parent / "data"
REPO = Path(__file__).resolve().parents[2]


def test_prints_the_dbc_file(capsys):
    assert main(["dbc"]) == 0
    assert capsys.readouterr().out == (REPO / "bridge" / "lgp30.dbc").read_text(encoding="utf-8")


def test_writes_the_dbc_with_o(tmp_path, capsys):
    out = tmp_path / "copy.dbc"
    assert main(["dbc", "-o", str(out)]) == 0
    assert capsys.readouterr().out == ""
    assert out.read_text(encoding="utf-8") == dbc_text()
    assert [m.frame_id for m in cantools.database.load_file(out).messages] == [
        0x100,
        0x101,
        0x110,
        0x120,
        0x130,
        0x131,
    ]


def test_table_matches_the_golden_catalogue(capsys):
    assert main(["dbc", "--table"]) == 0
    assert capsys.readouterr().out == (DATA / "dbc_table.txt").read_text(encoding="utf-8")


def test_table_through_the_installed_command():
    result = subprocess.run(
        [*LGP30, "dbc", "--table"], capture_output=True, text=True, check=False, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert "0x130 K3GNDisplay  DLC 8  cycle 100 ms  from K3GNGateway" in result.stdout
    assert "32.97 % of the bus (budget 50 %)" in result.stdout


def test_unwritable_output_is_one_line(tmp_path, capsys):
    assert main(["dbc", "-o", str(tmp_path / "missing" / "x.dbc")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lgp30 dbc: error: ") and err.count("\n") == 1
    assert "missing (parent of" in err and "does not exist" in err
