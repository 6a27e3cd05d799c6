"""``Pipeline(offload_refits=True)`` (``lgp30 log``): the refits made in a worker process reach the
sinks once they land, and the run ends with the summary of the synchronous pipeline; its live
recording, whose refits come after later windows, reads back and analyses to the same numbers."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from daq.analyze import recorded_setup
from daq.cli import main
from daq.cli._setup import recording_metadata
from daq.comparison import ModelComparison
from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.writer import IDENTIFICATION_TOPIC
from daq.pipeline import Pipeline, Sink
from daq.records import FrameBatch
from daq.sinks import RecorderSink
from model.identify import TractionFit

SOURCE = Path(__file__).parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"
BATCH = 4096


def assert_same(a: list[tuple[int, TractionFit]], b: list[tuple[int, TractionFit]]) -> None:
    """The same refits: end times and every field bit for bit (NaN equal to NaN: not identified yet)."""
    np.testing.assert_equal(
        [(t, dataclasses.asdict(f)) for t, f in a], [(t, dataclasses.asdict(f)) for t, f in b]
    )


class RefitProbe(Sink):
    """The refits handed to the sinks, in order."""

    def __init__(self) -> None:
        self.refits: list[tuple[int, TractionFit]] = []

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        self.refits.append((t_ns, fit))


@pytest.fixture(scope="module")
def source() -> tuple[FrameBatch, object, object]:
    with RecordingReader(SOURCE) as reader:
        calibration, site = recorded_setup(reader)
        frames = FrameBatch.concat(list(reader.iter_frames()))
    return frames, calibration, site


def _pipeline(source, path: Path, offload: bool) -> tuple[Pipeline, RefitProbe]:
    """The pipeline of ``lgp30 log`` (a live recording at ``path``), and a probe of its refits."""
    _, calibration, site = source
    metadata = recording_metadata(calibration, site, None)
    probe = RefitProbe()
    recorder = RecorderSink(Recorder(path, metadata=metadata, clock=lambda: 0), aligned=False)
    return Pipeline(calibration, ModelComparison(site), [recorder, probe], offload_refits=offload), probe


def _feed(pipeline: Pipeline, frames: FrameBatch, poll: bool) -> None:
    for start in range(0, len(frames), BATCH):
        pipeline.process(frames.slice(start, min(start + BATCH, len(frames))))
        if poll:
            pipeline.poll()


@pytest.fixture(scope="module")
def runs(source, tmp_path_factory) -> dict[bool, tuple[Path, dict, list]]:
    """Offloaded and not: the recording, the summary and the refits handed to the sinks."""
    out = {}
    for offload in (False, True):
        path = tmp_path_factory.mktemp("offload") / "log.mcap"
        pipeline, probe = _pipeline(source, path, offload)
        _feed(pipeline, source[0], poll=True)
        out[offload] = path, pipeline.finish(str(path)), probe.refits  # finish: the refits still due
    return out


def test_offloaded_refits_reach_the_sinks_and_the_summary_is_the_same(runs):
    _, summary, refits = runs[False]
    path, offloaded, offloaded_refits = runs[True]
    assert len(refits) > 3 and refits[-1][1].identified
    assert_same(offloaded_refits, refits)
    assert offloaded == {**summary, "recording": str(path)}


def test_poll_hands_on_the_refits_landed_meanwhile(source, runs, tmp_path):
    pipeline, probe = _pipeline(source, tmp_path / "log.mcap", offload=True)
    _feed(pipeline, source[0], poll=False)
    pipeline.identification.final()  # waits until every refit has landed, returning none of them
    pipeline.poll()
    assert_same(probe.refits, runs[False][2])
    pipeline.finish()
    assert_same(probe.refits, runs[False][2])  # none twice


def test_the_live_recording_with_late_refits_reads_back_and_analyses_the_same(runs, capsys):
    path, summary, refits = runs[True]
    with path.open("rb") as f:  # file order: a refit lands after windows later than its own
        messages = [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages(log_time_order=False)]
    windows = [t for topic, t in messages if topic == "/derived/TractiveState"]
    first_refit = messages.index((IDENTIFICATION_TOPIC, refits[0][0]))
    assert max(t for topic, t in messages[:first_refit] if topic == "/derived/TractiveState") > refits[0][0]
    assert windows == sorted(windows)
    with RecordingReader(path) as reader:
        recorded = reader.read_topic(IDENTIFICATION_TOPIC)
    assert recorded["log_time"].tolist() == [t for t, _ in refits]
    np.testing.assert_equal(
        recorded["traction_capacity_n"], [f.values["traction_capacity_n"] for _, f in refits]
    )
    assert main(["analyze", str(path), "--json"]) == 0
    offline = json.loads(capsys.readouterr().out)
    assert offline["damage"]["complete"] and offline["damage"]["chunks_out_of_order"] == 0
    for key, value in summary.items():
        assert offline[key] == value, key


def test_without_a_worker_the_logger_makes_its_refits_itself_and_says_so(tmp_path: Path) -> None:
    """The fork server needs a Unix socket in the temporary directory; a path too long for one (as a
    file system without sockets, e.g. the HIL VM's) leaves no worker: ``lgp30 log`` goes on with
    the refits in its own process and says so on one line."""
    long_tmp = tmp_path / ("d" * 60) / ("e" * 60)
    long_tmp.mkdir(parents=True)
    command = [sys.executable, "-m", "daq", "log", "-i", "virtual", "--duration", "1", "--json"]
    environment = {**os.environ, "TMPDIR": str(long_tmp)}
    done = subprocess.run(
        [*command, "--no-record"], capture_output=True, text=True, cwd=tmp_path, env=environment
    )
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stderr.splitlines() if "no worker could start" in line]
    want = "lgp30: warning: refits made in this process, no worker could start (AF_UNIX path too long)"
    assert said == [want]
    assert "Traceback" not in done.stderr and json.loads(done.stdout)["frames_received"] == 0
