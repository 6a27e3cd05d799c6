"""The campaign table and the papers' comparisons from hand-built run results."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from scipy import stats

from daq.campaign.stats import runs_needed
from daq.campaign.table import comparisons, scenario_rows, to_csv


def _result(name: str, load: float, infl: float, speed: float, force: float | None, **extra) -> dict:
    summary = {
        "tractive_force_kn_mean": force,
        "slip_mean": 0.1,
        "stuck_events": extra.pop("stuck", 0),
        **extra,
    }
    conditions = {
        "scenario": name,
        "load_kn": load,
        "inflation_reduction_pct": infl,
        "target_speed_kmh": speed,
        "terrain": "undrained",
    }
    return {"conditions": conditions, "summary": summary}


def test_row_has_the_t_interval_stand_rate_and_optional_keys() -> None:
    forces = [9.0, 9.5, 10.0, 11.0]
    runs = [
        _result(
            "a",
            26,
            15,
            12,
            f,
            stuck=int(i == 0),
            mobility={"measured": i < 3, "index": i, "reasons": {"measured": ["stood"]}},
        )
        for i, f in enumerate(forces)
    ]
    runs.append(_result("a", 26, 15, 12, None))  # a run stuck throughout: no mean force
    (row,) = scenario_rows(runs, Counter({"a": 2}))
    half = stats.t.ppf(0.975, 3) * np.std(forces, ddof=1) / 2
    assert row["runs"] == 5 and row["failures"] == 2
    assert row["force_kn_mean"] == pytest.approx(np.mean(forces), abs=1e-4)
    assert row["force_kn_ci_high"] - row["force_kn_mean"] == pytest.approx(half, abs=2e-4)
    assert row["stand_rate"] == 0.2
    assert row["mobility.measured"] == pytest.approx(3 / 4)
    assert row["mobility.index"] == pytest.approx(1.5)
    assert not any(column.startswith("mobility.reasons") for column in row)  # lists give no column
    assert "identified" not in row
    assert to_csv([row]).splitlines()[0].split(",")[:2] == ["scenario", "load_kn"]


def test_speed_comparisons_use_the_papers_differences_and_the_pooled_scatter() -> None:
    rng = np.random.default_rng(3)
    runs = [
        _result(f"26kn-15pct-{s:g}kmh", 26, 15, s, float(f))
        for s in (6.0, 10.0, 12.0)
        for f in rng.normal(10.0, 0.8, 5)
    ]
    found = {c["comparison"]: c for c in comparisons(runs)}
    c = found["speed 6 vs 12 km/h, Test I"]
    assert c["difference_kn"] == pytest.approx(11.05 - 9.50)
    assert c["difference_source"] == "paper"
    assert c["runs_needed_per_condition"] == runs_needed(11.05 - 9.50, c["pooled_sd_kn"])
    assert set(found) == {
        f"speed {a} vs {b} km/h, {t}" for a, b in ((6, 10), (6, 12), (10, 12)) for t in ("Test I", "Test II")
    }


def test_deflation_comparisons_use_the_campaigns_own_difference() -> None:
    runs = [_result(f"26kn-{i}pct", 26, i, 12, 9.0 + i / 10 + d) for i in (0, 15) for d in (-0.1, 0.1)]
    (c,) = comparisons(runs)
    assert c["comparison"] == "deflation 15 vs 0 %, 26 kN"
    assert c["difference_kn"] == pytest.approx(1.5) and c["difference_source"].startswith("campaign")
