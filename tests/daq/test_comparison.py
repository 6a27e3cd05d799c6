"""The live comparison's model set-up (one Reading, as ``lgp30 model``) and the model's run verdict."""

from __future__ import annotations

import numpy as np
import pytest

from daq.comparison import ModelComparison, SiteSetup, tyre_setting
from model.predict import contact_geometry
from model.reading import Reading
from model.tyre import tyre_contact

SITE = SiteSetup(
    load_n=26e3, inflation_reduction=0.15, condition="undrained", survey_seed=2009, path_length_m=200.0
)


def windows(slip: float, n: int = 50) -> dict[str, np.ndarray]:
    """``n`` windows at one slip with a valid force, spread along the first 50 m."""
    return {
        "slip": np.full(n, slip),
        "slip_valid": np.ones(n, bool),
        "tractive_force_n": np.full(n, 9e3),
        "force_valid": np.ones(n, bool),
        "distance_m": np.linspace(0.0, 50.0, n),
    }


@pytest.mark.parametrize("n_share", [2, 4])
def test_the_load_per_patch_is_the_readings_share(n_share):
    reading = Reading(n_share=n_share)
    comparison = ModelComparison(SITE, reading)
    tyre = tyre_contact(0.15, 26e3 / n_share)
    assert comparison.contact.load_per_patch_n == 26e3 / n_share
    assert tyre_setting(SITE, reading) == tyre
    assert comparison.contact == contact_geometry(26e3, tyre.deflection_m, tyre.width_m, reading)
    setup = comparison.setup()
    assert setup["n_patches"] == n_share and setup["deflection_m"] == round(tyre.deflection_m, 5)


def test_the_critical_sinkage_is_the_readings():
    low = ModelComparison(SITE, Reading(critical_sinkage_m=0.05))
    high = ModelComparison(SITE, Reading(critical_sinkage_m=0.45))
    assert not low.compare(windows(0.2))["sinkage_ok"].any()
    assert high.compare(windows(0.2))["sinkage_ok"].all()
    assert high.setup()["critical_sinkage_m"] == 0.45


def test_the_run_verdict_names_the_failed_checks_with_their_numbers():
    comparison = ModelComparison(SITE)
    comparison.compare(windows(0.2))
    comparison.compare(windows(0.6))  # above the 40 % critical slip in half the windows
    run = comparison.run_mobility()
    pressure = comparison.contact.contact_pressure_pa / 1e3
    assert run.verdict in {"at_risk", "immobile"}
    assert run.reasons[0] == f"ground pressure {pressure:.1f} kPa > 17 kPa"
    assert "slip 60 % > 40 % critical in 50 % of the windows" in run.reasons


def test_without_a_valid_slip_the_model_verdict_is_unknown():
    comparison = ModelComparison(SITE)
    rows = windows(0.2)
    rows["slip_valid"][:] = False
    comparison.compare(rows)
    assert comparison.run_mobility().verdict == "unknown"
