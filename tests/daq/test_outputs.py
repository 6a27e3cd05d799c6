"""Outputs: never overwritten without --force, no link followed, no input destroyed, one line on ENOSPC."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bridge.dbc import dbc_text
from daq.cli import main
from daq.cli._setup import default_record_path
from daq.mcapio import RecordingReader
from daq.outputs import OutputError, claim, safe_name, write_atomic

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"
HAS_DEV_FULL = Path("/dev/full").exists()


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.fixture
def disk_full_after(monkeypatch, tmp_path):
    """Make ``os.write`` to files under ``tmp_path`` fail with ENOSPC once ``limit`` bytes went there."""

    def install(limit: int) -> None:
        real_write = os.write
        written = {"bytes": 0}

        def write(fd: int, data) -> int:
            if os.readlink(f"/proc/self/fd/{fd}").startswith(str(tmp_path)):
                if written["bytes"] + len(data) > limit:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                written["bytes"] += len(data)
            return real_write(fd, data)

        monkeypatch.setattr(os, "write", write)

    return install


def test_an_existing_output_is_kept_without_force_and_replaced_with_it(tmp_path, capsys):
    out = tmp_path / "bus.dbc"
    out.write_text("mine\n")
    assert main(["dbc", "-o", str(out)]) == 2
    assert "exists: refusing to overwrite it without --force" in _one_error_line(capsys)
    assert out.read_text() == "mine\n"
    assert main(["dbc", "-o", str(out), "--force"]) == 0
    assert out.read_text(encoding="utf-8") == dbc_text()


def test_a_symlink_is_never_followed(tmp_path, capsys):
    target = tmp_path / "precious.txt"
    target.write_text("keep me\n")
    link = tmp_path / "out.dbc"
    link.symlink_to(target)
    assert main(["dbc", "-o", str(link)]) == 2
    assert "symbolic link" in _one_error_line(capsys)
    assert main(["dbc", "-o", str(link), "--force"]) == 0  # --force replaces the link, not its target
    assert target.read_text() == "keep me\n"
    assert not link.is_symlink() and link.read_text(encoding="utf-8") == dbc_text()


def test_an_output_that_is_an_input_is_refused(tmp_path, capsys):
    source = tmp_path / "in.mcap"
    source.write_bytes(SAMPLE.read_bytes()[:4096])
    original = source.read_bytes()
    (tmp_path / "alias.mcap").hardlink_to(source)
    for output in ("in.mcap", "alias.mcap", "./in.mcap"):
        for option in ("--record", "--plot"):
            argv = ["analyze", str(source), option, str(tmp_path / output), "--force"]
            assert main(argv) == 2
            assert "is also an input" in _one_error_line(capsys)
    assert source.read_bytes() == original


def test_a_missing_parent_directory_is_an_error(tmp_path, capsys):
    assert main(["dbc", "-o", str(tmp_path / "missing" / "x.dbc")]) == 2
    assert "does not exist" in _one_error_line(capsys)
    assert not (tmp_path / "missing").exists()


def test_the_default_folder_is_created_and_said(tmp_path, capsys):
    path = claim(tmp_path / "runs" / "a.mcap", make_parent=True)
    assert path.parent.is_dir()
    assert capsys.readouterr().err == f"lgp30: created directory {tmp_path / 'runs'}\n"


@given(st.text())
def test_a_scenario_name_never_leaves_runs(name):
    path = default_record_path(name)
    assert path.parent == Path("runs") and path.name == os.path.basename(path.name)
    assert not path.name.startswith(".") and os.path.normpath(path) == str(path)
    assert safe_name(name) and "/" not in safe_name(name) and "\0" not in safe_name(name)


def test_a_hostile_scenario_name_is_made_safe():
    assert default_record_path("../../x").parent == Path("runs")
    assert safe_name("../../x") == "x"


def test_enospc_in_a_whole_file_write_leaves_the_old_file_and_no_temporary(tmp_path, disk_full_after):
    out = tmp_path / "table.md"
    out.write_text("old\n")
    disk_full_after(100)
    with pytest.raises(OutputError, match=f"cannot write {out}: disk full"):
        write_atomic(out, b"x" * 1000, force=True)
    assert out.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]


@pytest.mark.skipif(not HAS_DEV_FULL, reason="/dev/full is a Linux device")
@pytest.mark.parametrize(
    "argv",
    [["dbc", "-o", "/dev/full", "--force"], ["analyze", str(SAMPLE), "--plot", "/dev/full", "--force"]],
)
def test_a_full_disk_is_one_line(argv, capsys):
    assert main(argv) == 2
    assert "cannot write /dev/full: disk full" in _one_error_line(capsys)


def test_an_existing_rerun_file_is_kept(tmp_path, capsys):
    rrd = tmp_path / "dash.rrd"
    rrd.write_bytes(b"mine")
    argv = ["analyze", str(SAMPLE), "--rerun", "save", str(rrd)]
    assert main(argv) == 2
    assert "exists: refusing to overwrite it without --force" in _one_error_line(capsys)
    assert rrd.read_bytes() == b"mine"


def test_a_disk_that_fills_during_a_recording_keeps_the_summary_and_the_frames(
    tmp_path, capsys, disk_full_after
):
    path = tmp_path / "full.mcap"
    disk_full_after(150_000)  # a few chunks of frames
    assert main(["run", "--distance", "15", "--record", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # the run went on to its summary
    assert summary["frames_received"] > 5_000
    assert "disk full" in summary["recording_error"]
    assert captured.err.count("\n") == 1 and "disk full" in captured.err
    with RecordingReader(path) as reader:  # what was written before stays readable
        frames = sum(len(b) for b in reader.iter_frames())
        assert 0 < frames < summary["frames_received"] and reader.report.chunks_damaged == 0
