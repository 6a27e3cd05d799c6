"""Round trips through the recorder and back, by our reader and by the mcap library."""

from __future__ import annotations

import hashlib

import cantools
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.dbc_channels import snake_case
from daq.records import VERDICTS, BusStatistics, FrameBatch
from model.errors import ParameterError


def assert_same_frames(got: FrameBatch, want: FrameBatch) -> None:
    for name in ("t_ns", "arbitration_id", "is_extended", "is_remote", "is_error", "dlc", "data"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


def test_frames_with_every_flag_and_dlc_round_trip(tmp_path, batches):
    frames = batches.every_combination()
    path = tmp_path / "flags.mcap"
    with Recorder(path) as recorder:
        recorder.write_frames(frames)
    with RecordingReader(path) as reader:
        (batch,) = list(reader.iter_frames())
        assert reader.report.complete and reader.report.messages_read == len(frames)
        assert reader.channels == ["/can/can0"]
    assert_same_frames(batch, frames)


def test_mcap_library_decodes_every_frame_identically(tmp_path, batches):
    frames = batches.every_combination()
    path = tmp_path / "flags.mcap"
    with Recorder(path, can_channel="vcan0") as recorder:
        recorder.write_frames(frames)
    with open(path, "rb") as f:
        messages = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(messages) == len(frames)
    for i, (schema, channel, message, frame) in enumerate(messages):
        assert (schema.name, schema.encoding, channel.topic) == (
            "can_msgs/msg/Frame",
            "ros2msg",
            "/can/vcan0",
        )
        assert message.log_time == message.publish_time == frames.t_ns[i]
        assert frame.header.stamp.sec * 10**9 + frame.header.stamp.nanosec == frames.t_ns[i]
        assert frame.header.frame_id == "vcan0"
        assert frame.id == frames.arbitration_id[i] and frame.dlc == frames.dlc[i]
        assert (frame.is_extended, frame.is_rtr, frame.is_error) == (
            frames.is_extended[i],
            frames.is_remote[i],
            frames.is_error[i],
        )
        assert bytes(frame.data) == frames.data[i].tobytes()


def test_decoded_channels_match_cantools(tmp_path, batches, dbc_path):
    frames = batches.bus_frames(3000)
    path = tmp_path / "decoded.mcap"
    with Recorder(path, dbc_path=dbc_path) as recorder:
        recorder.write_frames(frames)
    database = cantools.database.load_file(dbc_path)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [(c.topic, s.name, m.log_time, d) for s, c, m, d in reader.iter_decoded_messages()]
    by_time = {int(t): i for i, t in enumerate(frames.t_ns)}
    checked = 0
    for topic, type_name, log_time, message in decoded:
        if not topic.startswith("/decoded/"):
            continue
        i = by_time[log_time]
        dbc_message = database.get_message_by_frame_id(int(frames.arbitration_id[i]))
        assert (topic, type_name) == (f"/decoded/{dbc_message.name}", f"lgp30_dbc/msg/{dbc_message.name}")
        want = dbc_message.decode(frames.data[i].tobytes(), decode_choices=False, scaling=True)
        for signal, value in want.items():
            assert getattr(message, snake_case(signal)) == pytest.approx(float(value), rel=1e-12, abs=1e-12)
        checked += 1
    assert checked == len(frames)


def test_windows_round_trip_through_the_derived_channels(tmp_path, batches):
    batch = batches.windows(40)
    path = tmp_path / "windows.mcap"
    with Recorder(path) as recorder:
        recorder.write_windows(batch)
    with RecordingReader(path) as reader:
        got = list(reader.iter_windows())
    assert len(got) == 8  # 4 s of windows, 0.5 s chunks (the default flush interval)
    for name in batch.column_names():
        joined = np.concatenate([getattr(g, name) for g in got])
        np.testing.assert_array_equal(joined, getattr(batch, name), err_msg=name)
    with open(path, "rb") as f:
        verdicts = [
            (d.verdict, d.measured_verdict, d.agree)
            for _, c, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
            if c.topic == "/derived/Verdict"
        ]
    expected = [
        (VERDICTS[m], VERDICTS[w], m == w != VERDICTS.index("unknown"))
        for m, w in zip(batch.verdict, batch.measured_verdict, strict=True)
    ]
    assert verdicts == expected
    assert {agree for _, _, agree in verdicts} == {True, False}


def test_bus_statistics_round_trip(tmp_path):
    stats = BusStatistics(received=10, decoded=6, lost={"TorqueBridge": 2, "RadarSpeed": 1}, error_frames=3)
    stats.rejected.update(unknown_id=1, wrong_dlc=1, out_of_range=1, malformed=1)
    path = tmp_path / "stats.mcap"
    with Recorder(path) as recorder:
        recorder.write_bus_statistics(2_000_000_000, stats)
    with RecordingReader(path) as reader:
        columns = reader.read_topic("/derived/BusStats")
    assert columns["log_time"].tolist() == [2_000_000_000]
    assert columns["lost"].tolist() == [3] and columns["rejected_malformed"].tolist() == [1]
    assert columns["received"].tolist() == [10] and columns["error_frames"].tolist() == [3]


def test_attachments_metadata_and_summary(tmp_path, batches, dbc_path):
    path = tmp_path / "meta.mcap"
    scenario = 'name = "sepang"\nseed = 42\n'
    metadata = {"calibration": {"mv_per_v_per_nm": "0.0012"}, "scenario": {"name": "sepang"}}
    with Recorder(path, dbc_path=dbc_path, scenario_toml=scenario, metadata=metadata) as recorder:
        recorder.write_frames(batches.bus_frames(5000))
    with RecordingReader(path) as reader:
        assert reader.attachments["scenario.toml"] == ("application/toml", scenario.encode())
        assert reader.attachments["lgp30.dbc"][1] == dbc_path.read_bytes()
        assert reader.metadata["calibration"] == metadata["calibration"]
        assert set(reader.metadata["lgp30"]) == {"version"}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics.message_count == 5000 * 2  # each frame and its decoded message
        assert summary.statistics.chunk_count == len(summary.chunk_indexes) >= 4  # 1 s chunks over 4.1 s
        assert {a.name for a in reader.iter_attachments()} == {"lgp30.dbc", "scenario.toml"}
        # any MCAP reader sees the checksum beside the values: SHA-256 of the canonical JSON
        canonical = b'["scenario",{"name":"sepang"}]'
        assert {m.name: m.metadata for m in reader.iter_metadata()}["scenario"] == {
            "name": "sepang",
            "sha256": hashlib.sha256(canonical).hexdigest(),
        }


def test_chunks_close_at_the_flush_interval_in_message_time(tmp_path, batches):
    path = tmp_path / "interval.mcap"
    with Recorder(path, flush_interval_s=0.5) as recorder:
        recorder.write_frames(batches.bus_frames(10_000, period_ns=100_000))  # 1 s of frames
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert [c.message_end_time - c.message_start_time < 500_000_000 for c in chunks] == [True, True]


def test_bad_input_names_the_field(tmp_path, batches):
    frames = batches.every_combination()
    with Recorder(tmp_path / "bad.mcap") as recorder:
        with pytest.raises(ParameterError, match=r"FrameBatch\.t_ns"):
            recorder.write_frames(FrameBatch(**{**frames.__dict__, "t_ns": frames.t_ns - 10**9}))
        with pytest.raises(ParameterError, match="metadata 'x'"):
            recorder.add_metadata("x", {"k": 1})
    with pytest.raises(ParameterError, match="flush_interval_s"):
        Recorder(tmp_path / "bad2.mcap", flush_interval_s=0)


def test_windows_of_an_older_schema_are_one_line_naming_what_they_lack(tmp_path, batches, monkeypatch):
    """A recording made when the Verdict message had no measured_verdict (before the measured
    mobility): the windows cannot be joined into today's columns, so the reader says so."""
    from daq import msg
    from daq.mcapio.errors import RecordingError

    today = msg.definition_text

    def older(type_name: str) -> str:
        text = today(type_name)
        if type_name.endswith("Verdict"):
            text = "\n".join(line for line in text.splitlines() if "measured_verdict" not in line)
        return text

    monkeypatch.setattr(msg, "definition_text", older)
    path = tmp_path / "older.mcap"
    with Recorder(path) as recorder:
        recorder.write_windows(batches.windows(10))
    monkeypatch.setattr(msg, "definition_text", today)
    with RecordingReader(path) as reader, pytest.raises(RecordingError) as info:
        list(reader.iter_windows())
    assert str(info.value) == (
        f"{path}: its windows lack measured_verdict (recorded by an older lgp30-daq); "
        f"lgp30 analyze {path} works them out again from its frames"
    )
