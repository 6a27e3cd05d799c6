"""The check mode (plant = "papers-model"): scenario keys, the plant's traction, truth.soil, and a
small version of the identification study (bench/identification.py) that can fail."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bench.identification import CHECK_SCENARIO, ERROR_TARGET, study
from model.errors import ParameterError
from model.identify import IDENTIFIED, lumped_soil, traction_model
from model.parameters import terrain_statistics
from model.plant.field_run import FieldRun
from model.plant.soil import PapersModelTraction, papers_model_soil
from model.predict import contact_geometry, predict
from model.scenario import load_scenario
from model.tyre import tyre_contact


def write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "check.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_check_mode_is_never_the_default():
    scenario = load_scenario("26kn-15pct-12kmh")
    assert scenario.plant == "field"
    assert "plant" not in scenario.as_dict()  # default files are as they were
    assert FieldRun(scenario).papers_traction is None


def test_plant_key_and_soil_table(tmp_path):
    path = write(tmp_path, 'plant = "papers-model"\n[papers_model_soil]\nK_w = 0.05\nc = 2000.0\n')
    scenario = load_scenario(path)
    assert scenario.plant == "papers-model"
    assert scenario.as_dict()["papers_model_soil"] == {"c": 2000.0, "K_w": 0.05}
    soil = papers_model_soil(scenario.terrain, dict(scenario.papers_model_soil))
    mean = terrain_statistics("undrained").mean
    assert (soil.K_w, soil.c, soil.k_p) == (0.05, 2000.0, mean.k_p)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('plant = "papers"\n', "plant = 'papers': must be 'field' or 'papers-model'"),
        ("[papers_model_soil]\nK_x = 1.0\n", "papers_model_soil.K_x = 1.0: unknown key"),
        ("[papers_model_soil]\nK_w = -1.0\n", "papers_model_soil.K_w = -1.0: must be > 0 m"),
        ('[papers_model_soil]\nK_w = "a"\n', "papers_model_soil.K_w = 'a': must be a valid number"),
    ],
)
def test_bad_check_mode_keys_name_the_key_and_value(tmp_path, text, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_scenario(write(tmp_path, text))


def test_the_plants_traction_is_the_papers_model():
    scenario = load_scenario(str(CHECK_SCENARIO))
    run = FieldRun(scenario)
    traction = run.papers_traction
    contact = contact_geometry(scenario.load_n, run.contact.deflection_m, run.contact.width_m)
    slip = np.linspace(0.01, 0.6, 12)
    full = predict(slip, traction.soil, contact).tractive_force_n
    np.testing.assert_allclose([traction(s) for s in slip], full, rtol=1e-12)
    assert traction(-0.1) == pytest.approx(-traction(0.1))


def test_truth_soil_echoes_what_the_plant_used():
    soil = papers_model_soil("drained", {"K_w": 0.03})
    contact = tyre_contact(0.15, 26e3 / 4)
    truth = PapersModelTraction(soil, 26e3, contact).truth()
    capacity, scale = lumped_soil(soil, contact_geometry(26e3, contact.deflection_m, contact.width_m))
    assert truth["K_w"] == 0.03 and truth["k_p"] == terrain_statistics("drained").mean.k_p
    assert (truth["traction_capacity_n"], truth["shear_slip_scale"]) == (float(capacity), float(scale))
    assert traction_model(0.2, capacity, scale) > 0


def test_run_plant_option_and_truth_soil_in_json():
    cmd = [sys.executable, "-m", "daq", "run", "--plant", "papers-model", "--distance", "15"]
    out = subprocess.run(
        [*cmd, "--no-record", "--json"], capture_output=True, text=True, timeout=600, check=True
    )
    summary = json.loads(out.stdout)
    soil = summary["truth"]["soil"]
    assert soil["K_w"] == terrain_statistics("undrained").mean.K_w
    assert set(IDENTIFIED) <= set(soil)
    assert {"identified", "identified_by_station", "adequacy"} <= set(summary)


def test_small_identification_study_in_check_mode():
    """3 seeds of 60 m: each quantity identified in every run, its interval covering the plant's
    value in at least 2 of 3, median relative error within the study's 5 % target."""
    result = study([1, 2, 3], 60.0, jobs=1)
    for name, row in result["quantities"].items():
        assert row["identified"] == 3, name
        assert row["coverage"] >= 2 / 3, (name, result["runs"])
        assert row["median_rel_error"] <= ERROR_TARGET, (name, result["runs"])
