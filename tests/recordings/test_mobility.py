"""Measured mobility on the shipped recordings matches the papers' field results for those conditions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from daq.cli import main

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"


@pytest.mark.parametrize(
    ("name", "measured"),
    [
        ("34.5kn-0pct-12kmh-150s", "immobile"),  # P2: "stuck almost all the times"
        ("26kn-15pct-12kmh", "mobile"),  # P2: "traversed effectively"
    ],
)
def test_analyze_gives_the_papers_mobility_with_the_models_beside_it(name, measured, capsys):
    assert main(["analyze", str(RECORDINGS / f"{name}.mcap"), "--json"]) == 0
    mobility = json.loads(capsys.readouterr().out)["mobility"]
    assert mobility["measured"] == measured
    assert mobility["model"] in {"mobile", "at_risk", "immobile"}
    assert mobility["agree"] == (mobility["model"] == measured)
    assert mobility["reasons"]["measured"] and mobility["reasons"]["model"]
    assert any("of the 200 m path" in r for r in mobility["reasons"]["measured"])
