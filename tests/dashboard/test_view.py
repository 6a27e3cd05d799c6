"""``lgp30 view FILE --save OUT.rrd``: our recordings and an MCAP written by python-can's logger."""

from __future__ import annotations

import itertools
from pathlib import Path

import can
import rerun as rr

import daq.cli
from daq.dashboard.layout import PLANE, READOUT

RECORDING = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"


def _entities(rrd: Path) -> dict[str, int]:
    rows: dict[str, int] = {}
    for chunk in rr.chunk.RrdReader(rrd).stream():
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def test_an_mcap_written_by_can_logger_opens_as_the_dashboard(tmp_path: Path, capsys) -> None:
    written = tmp_path / "canlogger.mcap"
    with can.LogReader(str(RECORDING)) as reader, can.Logger(str(written)) as logger:
        for message in itertools.islice(reader, 30_000):  # about 25 s of the rig's traffic
            logger(message)
    rrd = tmp_path / "view.rrd"
    assert daq.cli.main(["view", str(written), "--save", str(rrd)]) == 0
    err = capsys.readouterr().err
    assert "has no site set-up" in err and f"dashboard written to {rrd}" in err
    rows = _entities(rrd)
    assert rows["/traction/measured"] > 100 and rows[f"{PLANE}/measured"] > 100 and rows[READOUT] >= 1
    reader = rr.chunk.RrdReader(rrd)
    assert len(reader.blueprints()) == 1  # the layout travels with the file


def test_an_existing_output_is_refused_before_any_work(tmp_path: Path, capsys) -> None:
    for option, name in (("--save", "view.rrd"), ("--screenshot", "view.png")):
        existing = tmp_path / name
        existing.write_bytes(b"kept")
        assert daq.cli.main(["view", str(RECORDING), option, str(existing)]) == 2
        assert "refusing to overwrite it without --force" in capsys.readouterr().err
        assert existing.read_bytes() == b"kept"
    assert daq.cli.main(["view", str(RECORDING), "--save", str(RECORDING)]) == 2  # the input itself
    assert RECORDING.stat().st_size > 1e6
