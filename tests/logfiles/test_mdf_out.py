"""`lgp30 export FILE --mf4 OUT.mf4`: asammdf opens the file and finds every signal with its unit."""

from __future__ import annotations

import json

import numpy as np
import pytest
from asammdf import MDF

from bridge.dbc import load_database
from daq.analyze import analyze, frames_of, recorded_setup
from daq.cli import main
from daq.cli._sinks import DBC_FILE
from daq.mdfio.writer import WINDOW_UNITS, WINDOWS_GROUP
from daq.records import VERDICTS, WindowBatch

from .conftest import RUN


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "run.mf4"
    assert main(["export", str(RUN), "--mf4", str(out)]) == 0
    mdf = MDF(out)
    yield out, mdf
    mdf.close()


def _groups(mdf: MDF) -> dict[str, int]:
    return {group.channel_group.acq_name: index for index, group in enumerate(mdf.groups)}


def test_every_dbc_signal_is_a_channel_with_its_dbc_unit(exported, run_frames):
    _, mdf = exported
    groups = _groups(mdf)
    for message in load_database().messages:
        index = groups[message.name]
        frames = int(np.count_nonzero(run_frames.arbitration_id == message.frame_id))
        for signal in message.signals:
            channel = mdf.get(signal.name, index, raw=True)
            assert channel.unit == (signal.unit or ""), (message.name, signal.name)
            assert len(channel) == frames


def test_every_derived_column_is_a_channel_with_its_unit(exported, run_frames):
    _, mdf = exported
    index = _groups(mdf)[WINDOWS_GROUP]
    columns = [c for c in WindowBatch.column_names() if c != "t_ns"]
    assert set(WINDOW_UNITS) == set(columns)
    for column in columns:
        assert mdf.get(column, index, raw=True).unit == WINDOW_UNITS[column], column
    summary = json.loads(RUN.with_suffix(".json").read_text())
    for column, side in (("verdict", "model"), ("measured_verdict", "measured")):
        verdicts = mdf.get(column, index).samples  # the text table applied
        counts = {name: int(np.count_nonzero(verdicts == name.encode())) for name in VERDICTS}
        assert counts == summary["mobility"]["windows"][side], column
    frames, reader = frames_of(RUN)
    analysis = analyze(frames, *recorded_setup(reader), keep_windows=True)
    reader.close()
    windows = WindowBatch.concat(analysis.windows)
    for column in ("tractive_force_n", "slip", "model_force_n", "faults"):
        np.testing.assert_array_equal(mdf.get(column, index, raw=True).samples, getattr(windows, column))
    start_ns = int(run_frames.t_ns.min()) // 10**9 * 10**9  # the header's start: the first frame's second
    offsets = np.rint(mdf.get("slip", index).timestamps * 1e9).astype(np.int64)
    np.testing.assert_array_equal(offsets, windows.t_ns - start_ns)


def test_asammdf_bus_logging_decodes_the_raw_frames_with_our_dbc(exported, run_frames):
    _, mdf = exported
    extracted = mdf.extract_bus_logging({"CAN": [(str(DBC_FILE), 0)]})
    try:
        counts = extracted.get("BridgeCounts")
        rows = run_frames.arbitration_id == 0x100
        words = run_frames.data[rows].astype(np.int64)
        raw = words[:, 0] | words[:, 1] << 8 | words[:, 2] << 16
        expected = np.where(raw >= 1 << 23, raw - (1 << 24), raw)
        np.testing.assert_array_equal(counts.samples.astype(np.int64), expected)
    finally:
        extracted.close()


def test_the_export_analyses_to_the_runs_numbers(exported, capsys, run_figures):
    out, _ = exported
    assert main(["analyze", str(out), "--json", "--scenario", "26kn-15pct-12kmh"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {key: summary[key] for key in run_figures} == run_figures


def test_an_existing_output_is_replaced_only_with_force(tmp_path, capsys):
    out = tmp_path / "old.mf4"
    out.write_bytes(b"keep me")
    assert main(["export", str(RUN), "--mf4", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--mf4 {out}: exists; --force replaces it" in err and err.count("\n") == 1
    assert out.read_bytes() == b"keep me"
    assert main(["export", str(RUN), "--mf4", str(out), "--force"]) == 0
    assert out.read_bytes()[:3] == b"MDF"


def test_a_missing_input_is_a_one_line_error(tmp_path, capsys):
    assert main(["export", str(tmp_path / "none.mcap"), "--mf4", str(tmp_path / "x.mf4")]) == 2
    assert "none.mcap: no such file" in capsys.readouterr().err
