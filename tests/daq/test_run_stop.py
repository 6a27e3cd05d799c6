"""``lgp30 run`` says why it stopped and how far along the path it got; its time limit fits --distance."""

from __future__ import annotations

import argparse
import json

import pytest

from daq.cli import main
from daq.cli._setup import RunSetup
from daq.cli.run import _time_limited, stop_reason
from model.errors import ParameterError
from model.scenario import load_scenario


def _args(**kw) -> argparse.Namespace:
    base = dict(scenario=None, seed=None, distance=None, calibration=None, record=None, no_record=True)
    return argparse.Namespace(**{**base, "max_duration": None, **kw})


def test_stop_reasons() -> None:
    scenario = load_scenario("26kn-15pct-12kmh")  # 200 m, 300 s
    end = scenario.max_duration_ns
    assert stop_reason(200.0, 10**9, scenario, signalled=False, by_option=False) == "path covered"
    assert stop_reason(150.0, end, scenario, signalled=False, by_option=False) == "time limit"
    assert stop_reason(150.0, end, scenario, signalled=False, by_option=True) == "--max-duration"
    assert stop_reason(50.0, 10**9, scenario, signalled=True, by_option=False) == "signal"


def test_a_long_distance_raises_the_time_limit_and_says_so(capsys) -> None:
    args = _args(distance=6000.0)
    setup = _time_limited(RunSetup.from_args(args), args)
    assert setup.scenario.max_duration_s == 3600.0  # 6000 m at half of 12 km/h
    assert "the limit is now 3600 s" in capsys.readouterr().err
    short = _args(distance=100.0)
    assert _time_limited(RunSetup.from_args(short), short).scenario.max_duration_s == 300.0


def test_max_duration_sets_the_limit_and_bad_values_are_refused() -> None:
    args = _args(max_duration=12.5)
    assert _time_limited(RunSetup.from_args(args), args).scenario.max_duration_s == 12.5
    bad = _args(max_duration=-1.0)  # past the command line's check: the scenario's bound still holds
    with pytest.raises(ParameterError, match=r"max_duration_s = -1\.0: must be > 0 s"):
        _time_limited(RunSetup.from_args(bad), bad)


def test_a_bad_max_duration_is_one_line_naming_the_option(capsys) -> None:
    assert main(["run", "--max-duration", "-1", "--no-record"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--max-duration" in line and "'-1'" in line


def test_the_summary_says_why_the_run_stopped_and_how_far_it_got(capsys) -> None:
    assert main(["run", "--max-duration", "8", "--no-record", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stop_reason"] == "--max-duration" and summary["duration_s"] <= 8.0
    assert 0.0 < summary["path_progress"] < 0.2  # some 20 m of the 200 m path in 8 s from rest
    assert summary["truth"]["path_progress"] == pytest.approx(summary["path_progress"], abs=0.03)
