"""Calibration bands from the papers' field tests (P1 Sect 4, P2 Sect 3.2); see docs/plant.md."""

from __future__ import annotations

from dataclasses import replace

import pytest

from model.plant.calibration import RunSummary, simulate
from model.scenario import load_scenario

SEEDS = (2009, 2010)


def runs(name: str, max_duration_s: float = 300.0) -> list[RunSummary]:
    return [simulate(replace(load_scenario(name, seed=s), max_duration_s=max_duration_s)) for s in SEEDS]


@pytest.mark.slow
def test_26kn_15pct_traverses_with_field_tractive_force() -> None:
    for r in runs("26kn-15pct-12kmh"):
        assert 8.5e3 < r.tractive_force_n < 12.0e3  # P1: 9.5 / 9.46 kN at 12 km/h
        assert 0.05 < r.slip < 0.40  # mostly below the critical 40 %
        assert r.stuck_events == 0  # P2: traversed effectively at 15 %
        assert r.distance_m >= 200.0


@pytest.mark.slow
def test_full_inflation_sticks_frequently_and_heavy_load_is_worse() -> None:
    light = runs("26kn-0pct-12kmh")
    heavy = runs("34.5kn-0pct-12kmh", max_duration_s=100.0)
    assert all(r.stuck_events >= 2 for r in light)  # P2: stuck frequently at full inflation
    assert all(r.stuck_s > 0.5 * r.duration_s for r in heavy)  # P2: stuck almost all the time
    assert min(r.stuck_s / r.duration_s for r in heavy) > max(r.stuck_s / r.duration_s for r in light)


@pytest.mark.slow
def test_slower_runs_pull_harder() -> None:
    slow = runs("26kn-15pct-6kmh")
    fast = runs("26kn-15pct-12kmh")
    for s, f in zip(slow, fast, strict=True):
        assert (
            1.05 < s.tractive_force_n / f.tractive_force_n < 1.35
        )  # P1: 11.05/9.5 = 1.16, 11.76/9.46 = 1.24
