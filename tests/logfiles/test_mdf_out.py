"""`lgp30 export FILE --mf4 OUT.mf4`: asammdf opens the file and finds every signal with its unit, and the
recording's set-up travels with it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from asammdf import MDF

from bridge.dbc import load_database
from daq.analyze import analyze, frames_of, recorded_setup
from daq.cli import main
from daq.cli._sinks import DBC_FILE
from daq.mcapio import RecordingReader
from daq.mdfio.setup import METADATA_ATTACHMENT, read_mdf_setup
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
    said = capsys.readouterr().out
    mobility = json.loads(RUN.with_suffix(".json").read_text())["mobility"]
    assert said.startswith(f"lgp30 export: wrote {out} (") and "None" not in said
    assert f"mobility measured {mobility['measured']}, model {mobility['model']}" in said


def test_a_missing_input_is_a_one_line_error(tmp_path, capsys):
    assert main(["export", str(tmp_path / "none.mcap"), "--mf4", str(tmp_path / "x.mf4")]) == 2
    assert "none.mcap: no such file" in capsys.readouterr().err


def _analyzed(capsys, path) -> tuple[dict, str]:
    assert main(["analyze", str(path), "--json"]) == 0, capsys.readouterr().err
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


def test_the_export_carries_the_recorded_setup_and_analyses_as_the_mcap_does(exported, capsys):
    out, _ = exported
    setup = read_mdf_setup(out)
    with RecordingReader(RUN) as reader:
        assert setup.metadata_records == reader.metadata_records  # checksums and all
        assert setup.attachments == reader.attachments  # the DBC and scenario.toml
    from_mdf, err = _analyzed(capsys, out)
    assert err == ""  # no "has no site set-up" guess, no integrity warning
    from_mcap, _ = _analyzed(capsys, RUN)
    assert from_mdf["damage"] == {
        "metadata": {"calibration": "verified", "site": "verified"},
        "setup_problems": [],
    }
    for summary in (from_mdf, from_mcap):
        del summary["damage"], summary["recording"]
    assert from_mdf == from_mcap


def _rewritten(source, target, change) -> None:
    """``source`` saved as ``target`` with its embedded records replaced by ``change(records)``'s bytes."""
    mdf = MDF(source)
    try:
        kept = [a for a in mdf.attachments if a.file_name != METADATA_ATTACHMENT]
        (embedded,) = [a for a in mdf.attachments if a.file_name == METADATA_ATTACHMENT]
        data = change(json.loads(bytes(embedded.extract())))
        mdf.attachments = kept
        mdf.attach(data, file_name=METADATA_ATTACHMENT, mime="application/json")
        mdf.save(target, overwrite=True)
    finally:
        mdf.close()


def _changed_radius(records: dict) -> bytes:
    records["calibration"]["rolling_radius_m"] = "0.61"  # checksum left as it was
    return json.dumps(records).encode()


def _unsealed_site(records: dict) -> bytes:
    del records["site"]["sha256"]
    return json.dumps(records).encode()


@pytest.mark.parametrize(
    ("change", "statuses", "warning"),
    [
        (
            _changed_radius,
            {"calibration": "mismatch", "site": "verified"},
            "calibration metadata does not match",
        ),
        (_unsealed_site, {"calibration": "verified", "site": "unverified"}, "site metadata has no checksum"),
    ],
)
def test_a_changed_embedded_record_is_reported_as_an_mcaps_is(
    exported, tmp_path, capsys, change, statuses, warning
):
    damaged = tmp_path / "damaged.mf4"
    _rewritten(exported[0], damaged, change)
    summary, err = _analyzed(capsys, damaged)
    assert summary["damage"]["metadata"] == statuses
    assert err.count("\n") == 1 and warning in err
    again = tmp_path / "again.mf4"  # an export of the damaged file keeps the record as it found it
    assert main(["export", str(damaged), "--mf4", str(again)]) == 0
    assert read_mdf_setup(again).metadata_records == read_mdf_setup(damaged).metadata_records


@pytest.mark.parametrize(
    "change",
    [lambda records: b"{not json", lambda records: json.dumps({"site": {"load_n": 26000.0}}).encode()],
    ids=["not JSON", "a number for text"],
)
def test_an_unreadable_embedded_setup_is_a_one_line_error(exported, tmp_path, capsys, change):
    damaged = tmp_path / "damaged.mf4"
    _rewritten(exported[0], damaged, change)
    assert main(["analyze", str(damaged)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{damaged}: the embedded {METADATA_ATTACHMENT} is damaged" in err


def test_a_file_without_setup_embeds_the_one_the_options_name(exported, tmp_path, capsys):
    bare = tmp_path / "bare.mf4"
    mdf = MDF(exported[0])
    mdf.attachments = []
    mdf.save(bare)
    mdf.close()
    assert read_mdf_setup(bare) is None
    out = tmp_path / "named.mf4"
    assert main(["export", str(bare), "--mf4", str(out), "--scenario", "26kn-15pct-12kmh"]) == 0
    capsys.readouterr()
    setup = read_mdf_setup(out)
    assert set(setup.metadata_status.values()) == {"verified"}
    assert setup.metadata["scenario"] == {"name": "26kn-15pct-12kmh", "seed": "2009"}
    assert set(setup.attachments) == {"lgp30.dbc", "scenario.toml"}
    named, err = _analyzed(capsys, out)
    assert err == ""
    from_mcap, _ = _analyzed(capsys, RUN)
    assert {key: named[key] for key in ("tractive_force_kn_mean", "slip_mean", "mobility")} == {
        key: from_mcap[key] for key in ("tractive_force_kn_mean", "slip_mean", "mobility")
    }
