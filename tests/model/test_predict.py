"""The façade: contact geometry, predict over arrays, every Reading option, mobility, variability."""

from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.errors import ParameterError
from model.parameters import TerrainProperties, limits, terrain_statistics
from model.predict import (
    Prediction,
    contact_geometry,
    mobility,
    predict,
    traction_curve,
    variability_pct,
)
from model.reading import OPTIONS, PRIMARY, Reading

UNDR = terrain_statistics("undrained").mean
CONTACT = contact_geometry(34.5e3, 0.03)


def test_contact_geometry():
    c = contact_geometry(26e3, 0.03, width_m=0.5, reading=Reading(n_share=2, dh_mode="wong"))
    assert pytest.approx(2 * np.sqrt(0.03 * (c.D - 0.03))) == c.H
    assert c.D_h == pytest.approx(2 * 0.5 * c.H / (0.5 + c.H))
    assert (c.n_patches, c.load_per_patch_n, c.B) == (2, 13e3, 0.5)
    assert c.contact_pressure_pa == pytest.approx(13e3 / (0.5 * c.H))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"load_n": -1.0, "deflection_m": 0.03}, r"load.*-1\.0"),
        ({"load_n": 1e3, "deflection_m": 0.6069}, r"deflection.*0\.6069"),
        ({"load_n": 1e3, "deflection_m": 0.0}, r"deflection.*0\.0"),
        ({"load_n": 1e3, "deflection_m": 0.03, "width_m": 0.0}, r"width.*0\.0"),
    ],
)
def test_contact_geometry_rejects(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        contact_geometry(**kwargs)


@pytest.mark.parametrize(("slip", "bad"), [(0.0, "0.0"), (1.2, "1.2"), ([0.2, -0.1, 2.0], "-0.1")])
def test_slip_outside_unit_interval(slip, bad):
    with pytest.raises(ParameterError, match=rf"slip.*{bad}"):
        predict(slip, UNDR, CONTACT)


def test_nan_slip_gives_nan_force():
    f = traction_curve([np.nan, 0.2], UNDR, CONTACT)
    assert np.isnan(f[0]) and np.isfinite(f[1])


def test_impossible_terrain_rejected():
    with pytest.raises(ParameterError, match=r"terrain\.k_p.*-1"):
        predict(0.2, replace(UNDR, k_p=np.array([1e5, -1.0])), CONTACT)
    with pytest.raises(ParameterError, match="terrain: unknown condition 'mud'"):
        terrain_statistics("mud")


def test_broadcast_grid_shape():
    stations = TerrainProperties(
        **{f.name: np.full(5, getattr(UNDR, f.name)) for f in fields(TerrainProperties)}
    )
    p = predict(np.array([0.2, 0.3, 0.4])[:, None], stations, CONTACT)
    for f in fields(Prediction):
        assert getattr(p, f.name).shape == (3, 5), f.name


def test_force_is_sum_over_patches_and_falls_as_one_over_slip():
    p = predict(np.array([0.2, 0.3, 0.4]), UNDR, CONTACT)
    one = predict(
        0.2, UNDR, contact_geometry(34.5e3 / 4, 0.03, reading=Reading(n_share=1)), Reading(n_share=1)
    )
    assert p.tractive_force_n[0] == pytest.approx(4 * float(one.tractive_force_n))
    assert p.tractive_force_n[1] / p.tractive_force_n[0] == pytest.approx(2 / 3, abs=0.01)
    assert p.total_resistance_n == pytest.approx(p.compaction_n + p.bulldozing_n + p.tyre_deformation_n)


def test_eq2_sinkage_gives_contact_pressure_back():
    p = predict(0.2, UNDR, CONTACT)
    from model.pressure import ground_pressure

    assert ground_pressure(p.sinkage_m, UNDR.k_p, UNDR.m_m, CONTACT.D_h) == pytest.approx(
        p.contact_pressure_pa
    )


# Every option value must change the prediction (none is a dead switch).
FIELD_OF = {
    "dh_mode": "sinkage_m",
    "exit_mode": "kinematic_slip",
    "x_mode": "tractive_force_n",
    "kinematic": "kinematic_slip",
    "sinkage": "sinkage_m",
    "w_bc": "w_bc_n",
    "shear": "tractive_force_n",
    "traction": "tractive_force_n",
    "sigma_load": "tractive_force_n",
    "rh_constants": "tyre_deformation_n",
}


@pytest.mark.parametrize(("name", "value"), [(n, v) for n, vs in OPTIONS.items() for v in vs[1:]])
def test_every_option_changes_its_result(name, value):
    reading = replace(PRIMARY, **{name: value})
    contact = contact_geometry(34.5e3, 0.03, reading=reading)
    base = getattr(predict(0.2, UNDR, CONTACT), FIELD_OF[name])
    other = getattr(predict(0.2, UNDR, contact, reading), FIELD_OF[name])
    assert not np.allclose(base, other, rtol=1e-6, equal_nan=True)


@pytest.mark.parametrize("name", ["n_share", "n_ruts", "critical_sinkage_m"])
def test_numeric_options_change_results(name):
    reading = replace(PRIMARY, **{name: {"n_share": 2, "n_ruts": 1, "critical_sinkage_m": 0.12}[name]})
    p0 = predict(0.2, UNDR, CONTACT)
    p1 = predict(0.2, UNDR, contact_geometry(34.5e3, 0.03, reading=reading), reading)
    field = {"n_share": "sinkage_m", "n_ruts": "compaction_n", "critical_sinkage_m": "terrain_pressure_pa"}[
        name
    ]
    assert getattr(p1, field) != pytest.approx(getattr(p0, field))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dh_mode": "hex"}, "dh_mode.*'hex'"),
        ({"n_share": 0}, "n_share.*0"),
        ({"n_ruts": 1.5}, "n_ruts.*1.5"),
        ({"critical_sinkage_m": -0.1}, "critical_sinkage_m.*-0.1"),
        ({"w_bc": "eq27"}, "w_bc.*'eq27'"),
    ],
)
def test_reading_rejects(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Reading(**kwargs)


def test_printed_eq27_with_eq28_sinks_past_the_ground_clearance():
    reading = Reading(sinkage="eq28", w_bc="printed")
    p = predict(0.2, UNDR, CONTACT, reading)
    assert p.w_bc_n < 0 and p.sinkage_m > limits().ground_clearance_m
    from model.load import vertical_load

    balance = vertical_load(
        p.sinkage_m, 0.03, CONTACT.B, CONTACT.D, CONTACT.H, UNDR.k_p, UNDR.m_m, CONTACT.D_h, "printed"
    )
    assert balance == pytest.approx(CONTACT.load_per_patch_n, rel=1e-9)


terrain_values = st.fixed_dictionaries(
    {
        "k_p": st.floats(5e4, 5e5),
        "m_m": st.floats(0.0, 8e4),
        "c": st.floats(0.0, 5e3),
        "phi": st.floats(0.05, 0.8),
        "K_w": st.floats(0.003, 0.05),
        "gamma": st.floats(500.0, 3000.0),
    }
)


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(1e-4, 1.0), terrain_values), min_size=1, max_size=6),
    st.sampled_from(
        [PRIMARY, Reading(sinkage="eq28", w_bc="exact"), Reading(shear="janosi", traction="eq29")]
    ),
)
def test_array_result_equals_elementwise(points, reading):
    slips = np.array([s for s, _ in points])
    terrain = TerrainProperties(**{k: np.array([t[k] for _, t in points]) for k in points[0][1]})
    contact = contact_geometry(26e3, 0.03, reading=reading)
    vec = predict(slips, terrain, contact, reading)
    for k, (s, t) in enumerate(points):
        one = predict(s, TerrainProperties(**t), contact, reading)
        for f in fields(Prediction):
            assert getattr(one, f.name) == pytest.approx(getattr(vec, f.name)[k], rel=1e-12, nan_ok=True)


def test_mobility_rule():
    p = predict(np.array([0.2, 0.2, 0.2]), UNDR, CONTACT)
    lim = limits()
    p = replace(
        p,
        sinkage_m=np.array([0.05, 0.05, 0.5]),
        contact_pressure_pa=np.array([10e3, 10e3, 10e3]),
        total_resistance_n=np.array([1.0, 1.0, 1.0]),
    )
    m = mobility(p, np.array([0.1, 0.5, 0.1]), lim)
    assert m.verdict.tolist() == ["mobile", "at_risk", "immobile"]
    assert m.slip_ok.tolist() == [True, False, True] and m.clearance_ok.tolist() == [True, True, False]
    stuck = mobility(replace(p, total_resistance_n=np.full(3, 1e9)), 0.1, lim)
    assert stuck.verdict.tolist() == ["immobile"] * 3 and not stuck.traction_ok.any()
    real = mobility(predict(0.2, UNDR, CONTACT), 0.2)
    assert not real.pressure_ok and not real.sinkage_ok and str(real.verdict) == "at_risk"


def test_mobility_takes_the_critical_sinkage_of_the_reading():
    p = replace(predict(0.2, UNDR, CONTACT), sinkage_m=np.array([0.11]))
    assert not mobility(p, 0.2).sinkage_ok  # primary reading: 0.10 m
    assert mobility(p, 0.2, reading=Reading(critical_sinkage_m=0.12)).sinkage_ok


def test_variability():
    assert variability_pct([10.0, 10.0], [12.0, 7.0]) == pytest.approx(25.0)
    assert variability_pct([10.0, np.nan, 10.0], [12.0, 3.0, np.nan]) == pytest.approx(20.0)
    assert np.isnan(variability_pct([np.nan], [1.0]))
    with pytest.raises(ParameterError, match="shape"):
        variability_pct([1.0, 2.0], [1.0])
