"""Measured mobility (daq.mobility): windows hand-built from speeds, per window and per run."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from daq.mobility import MeasuredMobility
from daq.records import VERDICTS

PERIOD_S = 0.1
V_WHEEL = 12.0 / 3.6  # theoretical speed at 12 km/h [m/s]


def drive(spells: list[tuple[float, float]]) -> dict[str, np.ndarray]:
    """Windows of ``(seconds, slip)`` spells at 12 km/h theoretical speed; slip 1 is standing."""
    slip = np.concatenate([np.full(round(s / PERIOD_S), x) for s, x in spells])
    v_theo = np.full(slip.size, V_WHEEL)
    v_true = v_theo * (1.0 - slip)
    return {
        "v_true_mps": v_true,
        "v_theoretical_mps": v_theo,
        "slip_valid": np.ones(slip.size, bool),
        "distance_m": np.cumsum(v_true * PERIOD_S),
    }


def names(codes: np.ndarray) -> list[str]:
    return [VERDICTS[c] for c in codes]


def test_steady_driving_below_the_critical_slip_is_mobile_and_covers_the_path():
    rows = drive([(80.0, 0.20)])  # 213 m at 20 % slip
    mob = MeasuredMobility(PERIOD_S, path_length_m=200.0)
    codes = names(mob.classify(rows))
    assert codes[0] == "unknown"  # not yet driven over half the 5 s horizon
    assert set(codes[30:]) == {"mobile"}
    run = mob.run()
    assert run.verdict == "mobile" and mob.stuck_events == 0
    assert run.reasons[:2] == ["covered 213 m of the 200 m path in 80 s", "never stood"]


@pytest.mark.parametrize(("slip", "verdict"), [(0.39, "mobile"), (0.41, "at_risk")])
def test_the_trailing_slip_is_judged_against_the_critical_40_pct(slip, verdict):
    mob = MeasuredMobility(PERIOD_S, path_length_m=50.0)
    codes = names(mob.classify(drive([(40.0, slip)])))
    assert set(codes[50:]) == {verdict}
    assert mob.run().verdict == verdict


def test_a_stand_is_at_risk_for_its_first_second_then_immobile():
    rows = drive([(10.0, 0.2), (3.0, 1.0), (10.0, 0.2)])
    mob = MeasuredMobility(PERIOD_S, path_length_m=50.0)
    codes = names(mob.classify(rows))
    stand = codes[100:130]
    assert stand[:9] == ["at_risk"] * 9  # spinning in place, not yet 1 s
    assert set(stand[9:]) == {"immobile"}
    assert mob.stuck_events == 1 and mob.stuck_windows == 21
    run = mob.run()
    assert run.verdict == "at_risk" and "stood once" in run.reasons  # 53 m: covered, but stood


def test_a_run_that_stands_and_ends_short_of_its_path_is_immobile():
    rows = drive([(10.0, 0.2), (3.0, 1.0), (10.0, 0.2), (3.0, 1.0)])
    mob = MeasuredMobility(PERIOD_S, path_length_m=200.0)
    mob.classify(rows)
    run = mob.run()
    assert run.verdict == "immobile" and mob.stuck_events == 2
    assert run.reasons[0] == "covered 53 m of the 200 m path in 26 s before the run ended"


def test_no_valid_speed_gives_unknown():
    rows = drive([(5.0, 0.2)])
    rows["slip_valid"][:] = False
    rows["v_true_mps"][:] = np.nan
    mob = MeasuredMobility(PERIOD_S, path_length_m=200.0)
    assert set(names(mob.classify(rows))) == {"unknown"}
    assert mob.run().verdict == "unknown"


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(1, 259), max_size=6, unique=True))
def test_the_result_does_not_depend_on_how_the_windows_are_batched(cuts):
    rows = drive([(8.0, 0.2), (2.0, 1.0), (6.0, 0.5), (10.0, 0.1)])
    whole = MeasuredMobility(PERIOD_S, path_length_m=100.0)
    expected = whole.classify(rows)
    parts = MeasuredMobility(PERIOD_S, path_length_m=100.0)
    bounds = [0, *sorted(cuts), 260]
    got = np.concatenate(
        [parts.classify({k: v[a:b] for k, v in rows.items()}) for a, b in itertools.pairwise(bounds)]
    )
    np.testing.assert_array_equal(got, expected)
    assert parts.run() == whole.run()
