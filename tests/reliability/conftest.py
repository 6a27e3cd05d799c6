"""Fixtures of the reliability tests: the harness on the path, a logger pipeline, the CLI."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from lgp30_cli import LGP30

from daq.cli._setup import calibration_for, comparison_for, site_of
from daq.pipeline import Pipeline
from model.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def make_pipeline():
    """A logger pipeline of the default scenario, with the given sinks."""

    def make(sinks=()) -> Pipeline:
        site = site_of(load_scenario("26kn-15pct-12kmh"))
        return Pipeline(calibration_for(site, None), comparison_for(site), sinks)

    return make


@pytest.fixture
def lgp30():
    """Run the installed ``lgp30`` command in the repository root; returns the CompletedProcess."""

    def run(*args: str, timeout: float = 60, **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run(
            [*LGP30, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout, **kwargs
        )

    return run
