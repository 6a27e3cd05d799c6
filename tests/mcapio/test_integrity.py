"""Metadata checksums: any change to a recorded value is found; records without one read as unverified."""

from __future__ import annotations

import hashlib
import io
import json

from hypothesis import given
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import Writer

from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.integrity import CHECKSUM_KEY, sealed, verified

keys = st.text(min_size=1, max_size=12).filter(lambda k: k != CHECKSUM_KEY)
records = st.dictionaries(keys, st.text(max_size=20), max_size=8)


@given(st.text(max_size=12), records)
def test_a_sealed_record_verifies_and_is_the_sha256_of_its_canonical_json(name, values):
    record = sealed(name, values)
    assert verified(name, record) == (values, "verified")
    canonical = json.dumps([name, dict(sorted(values.items()))], ensure_ascii=False, separators=(",", ":"))
    assert record[CHECKSUM_KEY] == hashlib.sha256(canonical.encode("utf-8")).hexdigest()


@given(st.text(max_size=12), records.filter(bool), st.data())
def test_any_change_of_one_value_is_a_mismatch(name, values, data):
    record = sealed(name, values)
    key = data.draw(st.sampled_from(sorted(values)))
    new = data.draw(st.text(max_size=20).filter(lambda v: v != values[key]))
    assert verified(name, {**record, key: new})[1] == "mismatch"
    assert verified(name + "x", record)[1] == "mismatch"  # a record renamed is changed too


@given(st.text(max_size=12), records)
def test_a_record_without_checksum_is_unverified(name, values):
    assert verified(name, values) == (values, "unverified")


def test_a_one_digit_change_in_a_recorded_file_is_found(tmp_path, batches):
    path = tmp_path / "cal.mcap"
    calibration = {"bridge_sensitivity_mv_v_per_nm": "0.0003672806", "pickup_gear_ratio": "1.0"}
    with Recorder(path, metadata={"calibration": calibration}) as recorder:
        recorder.write_frames(batches.bus_frames(100))
    with RecordingReader(path) as reader:
        assert reader.metadata["calibration"] == calibration
        assert reader.metadata_status == {"lgp30": "verified", "calibration": "verified"}
    data = path.read_bytes()
    assert data.count(b"0.0003672806") == 1
    path.write_bytes(data.replace(b"0.0003672806", b"0.0003672306"))  # same length, one digit
    with RecordingReader(path) as reader:
        assert reader.metadata["calibration"]["bridge_sensitivity_mv_v_per_nm"] == "0.0003672306"
        assert reader.metadata_status["calibration"] == "mismatch"
        assert reader.metadata_status["lgp30"] == "verified"


def test_an_older_recording_without_checksums_opens_unverified(tmp_path, batches):
    """A copy written by the mcap library, as our recorder did before checksums: same messages."""
    ours = tmp_path / "ours.mcap"
    with Recorder(ours, metadata={"site": {"load_n": "26000.0"}}) as recorder:
        recorder.write_frames(batches.bus_frames(300))
    older = io.BytesIO()
    with open(ours, "rb") as f:
        source = make_reader(f)
        writer = Writer(older)
        writer.start(profile="ros2", library="lgp30-daq/0.x")
        schemas, channels = {}, {}
        for schema, channel, message in source.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id]
                )
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        for record in source.iter_metadata():
            writer.add_metadata(record.name, {k: v for k, v in record.metadata.items() if k != CHECKSUM_KEY})
        writer.finish()
    with RecordingReader(io.BytesIO(older.getvalue())) as reader:
        assert sum(len(b) for b in reader.iter_frames()) == 300
        assert reader.metadata["site"] == {"load_n": "26000.0"}
        assert reader.metadata_status == {"lgp30": "unverified", "site": "unverified"}
