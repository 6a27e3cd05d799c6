"""The simulation cases of P2 Sect 3.1: loads x terrains on mean Table 1 terrain and along the path.

Each case is a JSON-ready dict that echoes every input it used (SI, unit-suffixed names) and the
model's results; ``lgp30 model`` prints them and ``docs/validation.md`` quotes them.
"""

from __future__ import annotations

import numpy as np

from model.parameters import TerrainProperties, json_value, limits, terrain_statistics
from model.predict import Contact, Prediction, contact_geometry, mobility, predict
from model.reading import PRIMARY, Reading
from model.terrain import TerrainProfile

SCALAR_RESULTS = (
    "contact_pressure_pa",
    "terrain_pressure_pa",
    "sinkage_m",
    "kinematic_slip",
    "w_bc_n",
    "entry_angle_rad",
    "traction_length_m",
    "compaction_n",
    "bulldozing_n",
    "tyre_deformation_n",
    "total_resistance_n",
)


def evaluate(slips: np.ndarray, terrain: TerrainProperties, contact: Contact, reading: Reading) -> dict:
    """Results at each slip (first axis) and terrain point (remaining axes), JSON-ready.

    Parameters
    ----------
    slips : numpy.ndarray
        Slips i (fractions).
    terrain : TerrainProperties
        Peat properties at one or more points.
    contact : Contact
        Geometry of one contact patch.
    reading : Reading
        Reading of the papers' model.

    Returns
    -------
    dict
        The scalar results of ``SCALAR_RESULTS`` (SI, unit-suffixed names), the tractive force [N]
        and [% of the load], the verdict per slip and the mobility checks.
    """
    slips = np.asarray(slips, dtype=float)
    grid = slips.reshape(slips.shape + (1,) * np.ndim(terrain.k_p))
    pred: Prediction = predict(grid, terrain, contact, reading)
    verdicts = mobility(pred, pred.kinematic_slip, limits(), reading)
    results = {name: json_value(getattr(pred, name)[0]) for name in SCALAR_RESULTS}
    results["tractive_force_n"] = {
        f"{s:g}": json_value(pred.tractive_force_n[k]) for k, s in enumerate(slips)
    }
    results["tractive_force_pct_weight"] = {
        f"{s:g}": json_value(100.0 * pred.tractive_force_n[k] / contact.load_n) for k, s in enumerate(slips)
    }
    results["verdict"] = {f"{s:g}": verdicts.verdict[k].tolist() for k, s in enumerate(slips)}
    results["checks"] = {
        name: getattr(verdicts, name)[0].tolist()
        for name in ("sinkage_ok", "clearance_ok", "pressure_ok", "slip_ok")
    }
    results["checks"]["traction_ok"] = {
        f"{s:g}": verdicts.traction_ok[k].tolist() for k, s in enumerate(slips)
    }
    return results


def _inputs(condition: str, terrain: TerrainProperties, contact: Contact, reading: Reading, slips) -> dict:
    return {
        "terrain_condition": condition,
        "terrain": terrain.as_dict(),
        "contact": contact.as_dict(),
        "reading": reading.as_dict(),
        "slip": [float(s) for s in slips],
    }


def mean_case(
    load_n: float,
    condition: str,
    deflection_m: float,
    width_m: float | None,
    slips,
    reading: Reading = PRIMARY,
) -> dict:
    """One case on the Table 1 mean terrain of ``condition``.

    Parameters
    ----------
    load_n : float
        Vehicle load W [N].
    condition : {'undrained', 'drained'}
        Terrain condition of Table 1.
    deflection_m : float
        Tyre deflection delta [m].
    width_m : float or None
        Contact width B [m]; None for the tyre's nominal section width.
    slips : array_like
        Slips i at which the tractive force is given (fractions).
    reading : Reading, default PRIMARY
        Reading of the papers' model.

    Returns
    -------
    dict
        ``kind`` ("mean"), the ``inputs`` it used and the ``results`` of `evaluate`.
    """
    terrain = terrain_statistics(condition).mean
    contact = contact_geometry(load_n, deflection_m, width_m, reading)
    return {
        "kind": "mean",
        "inputs": _inputs(condition, terrain, contact, reading, slips),
        "results": evaluate(slips, terrain, contact, reading),
    }


def path_case(
    load_n: float,
    condition: str,
    deflection_m: float,
    width_m: float | None,
    slips,
    reading: Reading = PRIMARY,
    seed: int = 2009,
    distribution: str = "lognormal",
) -> dict:
    """One case at the 15 survey stations of a profile drawn with ``seed``; results per station.

    Parameters
    ----------
    load_n : float
        Vehicle load W [N].
    condition : {'undrained', 'drained'}
        Terrain condition of Table 1.
    deflection_m : float
        Tyre deflection delta [m].
    width_m : float or None
        Contact width B [m]; None for the tyre's nominal section width.
    slips : array_like
        Slips i at which the tractive force is given (fractions).
    reading : Reading, default PRIMARY
        Reading of the papers' model.
    seed : int, default 2009
        Seed of the terrain profile.
    distribution : {'lognormal', 'truncnormal'}, default 'lognormal'
        Distribution of the station values (see `model.terrain.TerrainProfile.draw`).

    Returns
    -------
    dict
        ``kind`` ("path"), the ``inputs`` it used (with the seed, the distribution and the stations'
        positions [m]) and the ``results`` of `evaluate`.
    """
    profile = TerrainProfile.draw(condition, seed, distribution=distribution)
    contact = contact_geometry(load_n, deflection_m, width_m, reading)
    inputs = _inputs(condition, profile.stations, contact, reading, slips)
    inputs.update(seed=int(seed), distribution=distribution, station_x_m=profile.x_m.tolist())
    return {"kind": "path", "inputs": inputs, "results": evaluate(slips, profile.stations, contact, reading)}


def spread(values) -> dict[str, float]:
    """Minimum, median and maximum of a list of station values (NaN ignored).

    Parameters
    ----------
    values : array_like
        The station values.

    Returns
    -------
    dict of str to float
        ``min``, ``median`` and ``max``.
    """
    a = np.asarray(values, dtype=float)
    return {"min": float(np.nanmin(a)), "median": float(np.nanmedian(a)), "max": float(np.nanmax(a))}
