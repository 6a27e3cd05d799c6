"""The shipped sample recordings: reproducible on any CPU, and analysed to their live summaries."""

from __future__ import annotations

import ast
import contextlib
import io
import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from bridge.frames import FrameBatch
from daq.cli import main
from daq.mcapio import RecordingReader
from daq.mcapio.writer import BUS_STATS_TOPIC, DERIVED_TOPICS, EVENT_TOPIC
from model.identify import REPORTED_DIGITS

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
SHIPPED = sorted(RECORDINGS.glob("*.mcap"))


def test_the_papers_test_matrix_is_shipped():
    names = {p.stem for p in SHIPPED}
    for load in ("26kn", "34.5kn"):
        for pct in (0, 5, 10, 15):
            assert any(n.startswith(f"{load}-{pct}pct-12kmh") for n in names), (load, pct)
    assert {"26kn-15pct-6kmh", "26kn-15pct-10kmh"} <= names
    assert all(p.stat().st_size < 8e6 for p in SHIPPED)


@pytest.mark.parametrize("mcap", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_analyze_reproduces_the_live_summary(mcap, capsys):
    live = json.loads(mcap.with_suffix(".json").read_text())
    assert main(["analyze", str(mcap), "--json"]) == 0
    offline = json.loads(capsys.readouterr().out)
    skipped = ("truth", "recording", "stop_reason")  # why the live run stopped: not in the frames
    assert_same_summary(
        {k: v for k, v in offline.items() if k in live and k not in skipped},
        {k: v for k, v in live.items() if k not in skipped},
    )
    assert offline["damage"]["complete"]
    truth = live["truth"]
    # the logger's view against the plant's own: the stated budget (docs/logger.md)
    assert offline["tractive_force_kn_mean"] == pytest.approx(truth["tractive_force_kn_mean"], rel=0.03)
    assert offline["slip_mean"] == pytest.approx(truth["slip_mean"], abs=0.015)
    assert abs(offline["stuck_events"] - truth["stuck_events"]) <= 2


#: derived float values of a run made on another CPU may differ by this many units in the last place:
#: numpy evaluates float64 exp/log/pow/... with other code where AVX-512 is present (SVML), while
#: raw frames and everything else are bit-exact (docs/recording-format.md, "Reproducibility")
MAX_ULP = 16
#: derived columns that are exact differences of two others, checked as such rather than in ULP
#: (cancellation makes their ULP count relative to their own size unbounded)
DIFFERENCES = {"/derived/TractiveState": {"residual_n": ("tractive_force_n", "model_force_n")}}
#: every channel a recording made with ``--no-decoded`` holds besides the raw frames
DERIVED = (*DERIVED_TOPICS, BUS_STATS_TOPIC, EVENT_TOPIC)


def _record(out: Path, *options: str, env: dict[str, str] | None = None) -> dict:
    """``lgp30 run --record out --no-decoded --json`` with ``options`` in a fresh interpreter; its summary."""
    done = subprocess.run(
        [sys.executable, "-m", "daq", "run", "--record", str(out), "--no-decoded", "--json", *options],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    return json.loads(done.stdout)


def _without_version(metadata: dict[str, dict[str, str]]) -> dict[str, dict[str, str]]:
    """The metadata less the package version (which the file header also names)."""
    return {name: {k: v for k, v in values.items() if k != "version"} for name, values in metadata.items()}


def _assert_floats_close(made: np.ndarray, reference: np.ndarray, what: str) -> None:
    nan = np.isnan(reference)
    np.testing.assert_array_equal(np.isnan(made), nan, err_msg=f"{what}: NaN at other places")
    np.testing.assert_array_max_ulp(made[~nan], reference[~nan], maxulp=MAX_ULP)


def assert_same_run(made: Path, reference: Path) -> None:
    """Raw frames, metadata (less the version), attachments and every integer, boolean and string
    column bit-exact; derived floats within :data:`MAX_ULP`, differences exact."""
    with RecordingReader(made) as a, RecordingReader(reference) as b:
        frames_a, frames_b = (
            FrameBatch.concat(list(a.iter_frames())),
            FrameBatch.concat(list(b.iter_frames())),
        )
        for name in FrameBatch.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(frames_a, name), getattr(frames_b, name), err_msg=name)
        assert _without_version(a.metadata) == _without_version(b.metadata)
        assert a.attachments == b.attachments
        for topic in DERIVED:
            columns, expected = a.read_topic(topic), b.read_topic(topic)
            assert columns.keys() == expected.keys(), topic
            for key, values in columns.items():
                what = f"{topic} {key}"
                assert values.dtype == expected[key].dtype and values.shape == expected[key].shape, what
                if key in DIFFERENCES.get(topic, {}):
                    left, right = DIFFERENCES[topic][key]
                    np.testing.assert_array_equal(values, columns[left] - columns[right], err_msg=what)
                elif values.dtype.kind == "f":
                    _assert_floats_close(values, expected[key], what)
                else:
                    np.testing.assert_array_equal(values, expected[key], err_msg=what)


def _summary_less_recording(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "recording"}


#: the summary's entries that hold fits: a fit's last bits differ between CPUs (as :data:`MAX_ULP`
#: says), so one of its reported digits can round the other way
FIT_ENTRIES = ("identified", "identified_by_station")


def assert_same_summary(made: dict, reference: dict) -> None:
    """Every entry equal, but the numbers of the fits (:data:`FIT_ENTRIES`): within one unit of
    their last reported digit (:data:`model.identify.REPORTED_DIGITS`)."""
    assert made.keys() == reference.keys()
    for key, value in reference.items():
        if key in FIT_ENTRIES:
            _assert_same_shape_and_close(made[key], value, key)
        else:
            assert made[key] == value, key


def _assert_same_shape_and_close(made: object, reference: object, where: str) -> None:
    if isinstance(reference, dict):
        assert isinstance(made, dict) and made.keys() == reference.keys(), where
        for key, value in reference.items():
            _assert_same_shape_and_close(made[key], value, f"{where}/{key}")
    elif isinstance(reference, list):
        assert isinstance(made, list) and len(made) == len(reference), where
        for index, (mine, theirs) in enumerate(zip(made, reference, strict=True)):
            _assert_same_shape_and_close(mine, theirs, f"{where}[{index}]")
    elif isinstance(reference, float) and not isinstance(made, bool):
        assert made == pytest.approx(reference, rel=10.0 ** (1 - REPORTED_DIGITS), nan_ok=True), where
    else:
        assert made == reference, where


@pytest.mark.slow
def test_regenerating_a_recording_gives_the_same_run(tmp_path):
    """The shipped recording again, on whatever CPU and package version: see :func:`assert_same_run`,
    and the summary to its printed digits."""
    name = "26kn-15pct-12kmh"
    summary = _record(tmp_path / f"{name}.mcap", "--scenario", name)
    assert_same_run(tmp_path / f"{name}.mcap", RECORDINGS / f"{name}.mcap")
    shipped = json.loads((RECORDINGS / f"{name}.json").read_text())
    assert_same_summary(_summary_less_recording(summary), _summary_less_recording(shipped))


def _simd_features_found() -> list[str]:
    """The SIMD feature groups numpy found on this CPU beyond its build baseline (``numpy.show_runtime``)."""
    text = io.StringIO()
    with contextlib.redirect_stdout(text), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "threadpoolctl not found"
        np.show_runtime()
    found = re.search(r"'found': (\[[^]]*\])", text.getvalue())
    assert found, text.getvalue()
    return ast.literal_eval(found.group(1))


@pytest.mark.slow
def test_a_run_is_the_same_with_simd_features_disabled(tmp_path):
    """The same short run with numpy's dispatch to every found SIMD feature on, and off."""
    found = _simd_features_found()
    if not found:
        pytest.skip("numpy found no SIMD feature beyond its baseline on this CPU: nothing to disable")
    options = ("--scenario", "26kn-15pct-12kmh", "--distance", "30")
    plain = _record(tmp_path / "plain.mcap", *options)
    env = {**os.environ, "NPY_DISABLE_CPU_FEATURES": " ".join(found)}
    baseline = _record(tmp_path / "baseline.mcap", *options, env=env)
    assert_same_run(tmp_path / "baseline.mcap", tmp_path / "plain.mcap")
    assert_same_summary(_summary_less_recording(baseline), _summary_less_recording(plain))


def test_a_recording_carries_its_setup_and_opens_in_rerun():
    mcap = RECORDINGS / "26kn-15pct-12kmh.mcap"
    with RecordingReader(mcap) as reader:
        assert {"calibration", "site", "scenario", "lgp30"} <= set(reader.metadata)
        assert {"lgp30.dbc", "scenario.toml"} <= set(reader.attachments)
        assert reader.channels == ["/can/virtual"]
    rerun = Path(sys.executable).with_name("rerun")
    check = subprocess.run(
        [str(rerun), "mcap", "check", str(mcap)], capture_output=True, text=True, timeout=120
    )
    assert check.returncode == 0, check.stdout + check.stderr
