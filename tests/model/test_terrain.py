"""The 15-station terrain profile: positive, seeded, and Table 1's moments over a large draw."""

from dataclasses import fields

import numpy as np
import pytest

from model.errors import ParameterError
from model.parameters import TerrainProperties, terrain_statistics
from model.terrain import TerrainProfile


@pytest.mark.parametrize("distribution", ["lognormal", "truncnormal"])
@pytest.mark.parametrize("condition", ["undrained", "drained"])
def test_large_draw_matches_table1(condition, distribution):
    profile = TerrainProfile.draw(condition, 7, n_stations=40_000, distribution=distribution)
    stats = terrain_statistics(condition)
    for f in fields(TerrainProperties):
        values = np.asarray(getattr(profile.stations, f.name))
        mean, sd = float(getattr(stats.mean, f.name)), float(getattr(stats.sd, f.name))
        assert np.all(values > 0), f.name
        # truncation below 5 % of the mean shifts the widest distributions (m_m: SD/mean = 0.5) a little
        tol = 0.03 if distribution == "lognormal" else 0.08
        assert values.mean() == pytest.approx(mean, rel=tol), f.name
        assert values.std() == pytest.approx(sd, rel=max(tol, 0.05) * 2), f.name


def test_seeded_determinism_and_interpolation():
    a, b = TerrainProfile.draw("drained", 2009), TerrainProfile.draw("drained", 2009)
    c = TerrainProfile.draw("drained", 2010)
    assert np.array_equal(a.stations.k_p, b.stations.k_p) and not np.array_equal(
        a.stations.k_p, c.stations.k_p
    )
    assert len(a.x_m) == 15 and a.x_m[-1] == 200.0
    mid = a.at((a.x_m[0] + a.x_m[1]) / 2)
    assert mid.k_p == pytest.approx((a.stations.k_p[0] + a.stations.k_p[1]) / 2)
    assert a.at(-5.0).k_p == a.stations.k_p[0] and a.at(500.0).k_p == a.stations.k_p[-1]


def test_uniform_profile_is_the_means():
    stats = terrain_statistics("undrained")
    assert np.all(TerrainProfile.uniform(stats).at(np.linspace(0, 200, 7)).m_m == stats.mean.m_m)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"length_m": 0.0}, "length"), ({"n_stations": 1}, "stations"), ({"distribution": "beta"}, "'beta'")],
)
def test_bad_profile_arguments(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        TerrainProfile.draw("undrained", 1, **kwargs)
