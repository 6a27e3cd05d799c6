"""``lgp30 model``: JSON cases recompute from their echoed inputs, errors are one line, --validate."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from daq.cli import main
from model.kinematics import contact_length
from model.pressure import ground_pressure
from model.resistance import bulldozing, compaction

ROOT = Path(__file__).resolve().parents[2]
LGP30 = ROOT / ".venv" / "bin" / "lgp30"


@pytest.fixture(scope="module")
def cases():
    out = subprocess.run(
        [str(LGP30), "model", "--json"], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return json.loads(out.stdout)["cases"]


def test_all_cases_present(cases):
    keys = {(c["kind"], c["inputs"]["terrain_condition"], c["inputs"]["contact"]["load_n"]) for c in cases}
    assert keys == {
        (k, t, w) for k in ("mean", "path") for t in ("undrained", "drained") for w in (26e3, 34.5e3)
    }


def test_every_case_is_internally_consistent(cases):
    for case in cases:
        t, c, r = case["inputs"]["terrain"], case["inputs"]["contact"], case["results"]
        assert case["inputs"]["reading"]["sinkage"] == "eq2"
        kp, mm, dh = np.asarray(t["k_p_n_m3"]), np.asarray(t["m_m_n_m3"]), c["D_h_m"]
        z0 = np.asarray(r["sinkage_m"])
        assert c["H_m"] == pytest.approx(2 * np.sqrt(c["delta_m"] * (c["D_m"] - c["delta_m"])))
        assert c["H_m"] == pytest.approx(float(contact_length(c["delta_m"], c["D_m"])))
        assert c["D_h_m"] == pytest.approx(c["B_m"] * c["H_m"] / (c["B_m"] + c["H_m"]))
        assert c["load_per_patch_n"] * c["n_patches"] == pytest.approx(c["load_n"])
        pvc = c["load_per_patch_n"] / (c["B_m"] * c["H_m"])
        assert np.allclose(r["contact_pressure_pa"], pvc)
        assert np.allclose(ground_pressure(z0, kp, mm, dh), r["contact_pressure_pa"], rtol=1e-10)
        assert np.allclose(r["compaction_n"], compaction(z0, c["B_m"], kp, mm, dh, 2), rtol=1e-10)
        rb = bulldozing(
            z0, c["B_m"], np.asarray(t["gamma_n_m3"]), np.asarray(t["c_pa"]), np.asarray(t["phi_rad"])
        )
        assert np.allclose(r["bulldozing_n"], rb, rtol=1e-10)
        total = (
            np.asarray(r["compaction_n"])
            + np.asarray(r["bulldozing_n"])
            + np.asarray(r["tyre_deformation_n"])
        )
        assert np.allclose(r["total_resistance_n"], total)
        for s, f in r["tractive_force_n"].items():
            assert np.allclose(np.asarray(f) / c["load_n"] * 100, r["tractive_force_pct_weight"][s])
            assert set(np.atleast_1d(r["verdict"][s])) <= {"mobile", "at_risk", "immobile"}


def test_path_cases_echo_their_stations(cases):
    path = [c for c in cases if c["kind"] == "path"]
    for c in path:
        assert c["inputs"]["seed"] == 2009 and len(c["inputs"]["station_x_m"]) == 15
        assert len(c["inputs"]["terrain"]["k_p_n_m3"]) == 15 and len(c["results"]["sinkage_m"]) == 15


def test_text_table(capsys):
    assert (
        main(["model", "--load-kn", "26", "--terrain", "drained", "--slip", "0.2", "--dh-mode", "wong"]) == 0
    )
    out = capsys.readouterr().out
    assert "dh_mode=wong" in out and "drained" in out and "Along the path" in out


def test_options_reach_the_reading(capsys):
    assert (
        main(
            [
                "model",
                "--json",
                "--load-kn",
                "26",
                "--terrain",
                "undrained",
                "--n-share",
                "2",
                "--sinkage",
                "eq28",
                "--slip",
                "0.15",
            ]
        )
        == 0
    )
    case = json.loads(capsys.readouterr().out)["cases"][0]
    assert case["inputs"]["reading"]["n_share"] == 2 and case["inputs"]["reading"]["sinkage"] == "eq28"
    assert case["inputs"]["contact"]["load_per_patch_n"] == pytest.approx(13e3)
    assert list(case["results"]["tractive_force_n"]) == ["0.15"]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--load-kn", "-5"], "load-kn: must be > 0 kN, got -5.0"),
        (["--deflection-m", "0.7"], "deflection"),
        (["--terrain", "swamp"], "'swamp'"),
        (["--slip", "0.2", "1.5"], "slip: must be in (0, 1], got 1.5"),
        (["--slip", "0"], "slip"),
        (["--x-mode", "middle"], "x_mode: unknown value 'middle'"),
    ],
)
def test_bad_input_is_one_line_exit_2(argv, needle):
    out = subprocess.run(
        [sys.executable, "-m", "daq", "model", *argv], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in out.stderr


def test_validate_writes_the_table(tmp_path):
    target = tmp_path / "validation.md"
    assert main(["model", "--validate", "-o", str(target)]) == 0
    text = target.read_text()
    assert "lgp30 model --validate" in text
    for figure in (
        "0.24 / 0.28 m",
        "44.23 / 34.62 / 23.85",
        "17 kN/m^2",
        "0.10-0.12 m",
        "+40 %, +35 %",
        "9.81 / 19.62 kN",
        "11.05 / 10.15 / 9.50",
        "19.2 %",
    ):
        assert figure in text
    assert text == (ROOT / "docs" / "validation.md").read_text(), "docs/validation.md is stale: regenerate it"


def test_validate_quotes_only_the_papers_words():
    from model.validation import QUOTES

    text = (ROOT / "docs" / "validation.md").read_text()
    quoted = re.findall(r'"([^"]+)"', text)
    assert quoted and set(quoted) == set(QUOTES.values())


def test_validate_honours_the_reading_options(tmp_path):
    primary, other = tmp_path / "primary.md", tmp_path / "other.md"
    assert main(["model", "--validate", "-o", str(primary)]) == 0
    assert (
        main(["model", "--validate", "--n-share", "2", "--critical-sinkage-m", "0.12", "-o", str(other)]) == 0
    )
    head = other.read_text().splitlines()[2]
    assert "n_share = 2, critical_sinkage_m = 0.12" in head and "n_share = 2, delta = 0.03 m" in head
    assert "primary (n_share = 4" in primary.read_text().splitlines()[2]
    assert other.read_text() != primary.read_text()


def test_validate_refuses_a_width_it_would_not_use(tmp_path, capsys):
    assert main(["model", "--validate", "--width-m", "0.5", "-o", str(tmp_path / "v.md")]) == 2
    assert "width-m: --validate uses the tyre's nominal width" in capsys.readouterr().err
    assert not (tmp_path / "v.md").exists()
