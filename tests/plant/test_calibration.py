"""Calibration bands from the papers' field tests (P1 Sect 4, P2 Sect 3.2); see docs/plant.md."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import pytest

from model.plant.calibration import RunSummary, simulate
from model.scenario import load_scenario

SEEDS = (2009, 2010)


@cache
def runs(name: str, max_duration_s: float = 300.0) -> tuple[RunSummary, ...]:
    return tuple(simulate(replace(load_scenario(name, seed=s), max_duration_s=max_duration_s)) for s in SEEDS)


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
    rare = runs("26kn-5pct-12kmh")
    heavy = runs("34.5kn-0pct-12kmh", max_duration_s=150.0)
    assert sum(r.stuck_events for r in light) >= 4  # P2: stuck frequently at full inflation
    assert sum(r.stuck_events for r in rare) < sum(r.stuck_events for r in light)  # P2: very rarely at 5 %
    for r in heavy:  # P2: stuck almost all the time (65 % of 300 s over three seeds, docs/plant.md)
        assert r.stuck_s > 0.4 * r.duration_s and r.distance_m < 100.0
    assert min(r.stuck_s / r.duration_s for r in heavy) > max(r.stuck_s / r.duration_s for r in light)


@pytest.mark.slow
def test_heavy_load_progresses_with_reduced_inflation() -> None:
    very_frequent = runs("34.5kn-5pct-12kmh", max_duration_s=150.0)
    marginal = runs("34.5kn-15pct-12kmh")
    light = runs("26kn-15pct-12kmh")
    for f, m, lt in zip(very_frequent, marginal, light, strict=True):
        assert f.stuck_events >= 5 and f.distance_m > 30.0  # P2: very frequently stuck at 5 %, moving
        assert m.distance_m >= 200.0 and m.duration_s < 300.0  # P2: not traversed effectively at 15 %
        assert 1 <= m.stuck_events < f.stuck_events and m.stuck_events > lt.stuck_events
        assert m.distance_m / m.duration_s > f.distance_m / f.duration_s
        # P2: the tractive force of the 34.5 kN vehicle is higher than that of the 26 kN one
        assert 10e3 < m.tractive_force_n < 14e3 and m.tractive_force_n > lt.tractive_force_n


@pytest.mark.slow
def test_slower_runs_pull_harder_without_sticking() -> None:
    slow = runs("26kn-15pct-6kmh")
    fast = runs("26kn-15pct-12kmh")
    for s, f in zip(slow, fast, strict=True):
        assert 1.03 < s.tractive_force_n / f.tractive_force_n < 1.35  # P1: 11.05/9.5 = 1.16
    assert sum(s.stuck_events for s in slow) <= len(SEEDS)  # at most one stuck event per run on average
