"""The plant's own soil laws: mat rupture, sinkage with creep and slip-sinkage, traction and resistance.

These are deliberately *not* the papers' Eqs 1-35 (the logger compares against those): the plant has a
linear pressure-sinkage law with a surface-mat stiffness bonus, a logistic rupture of the root mat under
the peak contact pressure, a visco-plastic creep of the sinkage with loading time that saturates at
rest, a Mohr-Coulomb traction capacity with an exponential mobilisation in slip (Brixius 1987 form), and
a geometric rut resistance. All constants are in ``plant.toml`` [soil]; the laws and their calibration
are documented in ``docs/plant.md``.
Vectorised functions prepare the ground once per run; scalar functions run at every physics step.
The check mode (scenario ``plant = "papers-model"``) replaces the traction law by the papers' own
(:class:`PapersModelTraction`); it is never the default.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from model.identify import lumped_soil_for_tyre, traction_model
from model.parameters import TerrainProperties, terrain_statistics
from model.plant.config import SoilSpec
from model.tyre import TyreContact


def peak_pressure(mean_pressure_pa: float, tyre_pressure_pa: float, spec: SoilSpec) -> float:
    """Peak contact pressure under the tyre's crown: ``p_peak = p + a (p_t - p)``.

    A tyre sinking into soft ground spreads its load towards the mean, but its crown still presses
    with a share of its own stiffness; lowering the inflation lowers the peak directly.

    Parameters
    ----------
    mean_pressure_pa : float
        p = W_t/(b H), the flat-contact mean pressure [Pa].
    tyre_pressure_pa : float
        p_t = p_i + p_c, the inflation plus carcass pressure (what the tyre presses on a hard surface,
        Bekker) [Pa].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]). Its ``peak_pressure_share`` is a.

    Returns
    -------
    float
        Peak pressure p_peak [Pa].
    """
    return mean_pressure_pa + spec.peak_pressure_share * (tyre_pressure_pa - mean_pressure_pa)


def mat_rupture_weight(
    pressure_pa: float, cohesion_pa: np.ndarray, cohesion_ref_pa: float, spec: SoilSpec
) -> np.ndarray:
    """Share w in [0, 1] of the contact on a ruptured surface mat.

    ``w = 1 / (1 + exp(-(p/q - 1)/width))``, mat strength ``q = q_ref (c/c_ref)^a`` [Pa].

    Parameters
    ----------
    pressure_pa : float
        p, the peak contact pressure (``peak_pressure``) [Pa].
    cohesion_pa : numpy.ndarray
        Cohesion c [Pa].
    cohesion_ref_pa : float
        Reference cohesion c_ref [Pa].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]).

    Returns
    -------
    numpy.ndarray
        Rupture weight w [-].
    """
    q = spec.rupture_pressure_kpa * 1e3 * (cohesion_pa / cohesion_ref_pa) ** spec.rupture_cohesion_exponent
    return 1.0 / (1.0 + np.exp(-(pressure_pa / q - 1.0) / spec.rupture_width))


def static_sinkage(
    pressure_pa: float,
    k_p: np.ndarray,
    m_m: np.ndarray,
    rupture: np.ndarray,
    strength: np.ndarray,
    spec: SoilSpec,
) -> np.ndarray:
    """Sinkage at the reference speed without slip: ``z = p / ((k_p + f m_m) strength)``.

    Times ``1 + w (rupture_sinkage_factor - 1)`` on a ruptured mat.

    Parameters
    ----------
    pressure_pa : float
        Contact pressure p [Pa].
    k_p : numpy.ndarray
        Underlying peat stiffness k_p [N/m^3].
    m_m : numpy.ndarray
        Surface mat stiffness m_m [N/m^3].
    rupture : numpy.ndarray
        Rupture weight w [-] (``mat_rupture_weight``).
    strength : numpy.ndarray
        Fine-scale strength factor of the ground [-].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]). Its ``mat_stiffness_factor`` is f.

    Returns
    -------
    numpy.ndarray
        Static sinkage z [m].
    """
    z = pressure_pa / ((k_p + spec.mat_stiffness_factor * m_m) * strength)
    return z * (1.0 + rupture * (spec.rupture_sinkage_factor - 1.0))


def traction_coefficient(
    phi_rad: np.ndarray, rupture: np.ndarray, strength: np.ndarray, spec: SoilSpec
) -> np.ndarray:
    """Friction part of the traction capacity per unit load.

    ``mu = mu_ref (tan(phi)/mu_ref)^a strength (1 - w (1 - rupture_traction_factor))``.

    Parameters
    ----------
    phi_rad : numpy.ndarray
        Friction angle phi [rad].
    rupture : numpy.ndarray
        Rupture weight w [-] (``mat_rupture_weight``).
    strength : numpy.ndarray
        Fine-scale strength factor of the ground [-].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]).

    Returns
    -------
    numpy.ndarray
        Traction coefficient mu [-].
    """
    mu = spec.friction_reference * (np.tan(phi_rad) / spec.friction_reference) ** spec.friction_exponent
    return mu * strength * (1.0 - rupture * (1.0 - spec.rupture_traction_factor))


def creep_factor(speed_mps: float, spec: SoilSpec) -> float:
    """Sinkage multiplier of the visco-plastic peat, 1 at the reference speed v_ref.

    ``(1 + (v_ref/v_c)^n) / (1 + (|v|/v_c)^n)``. The creep sinkage grows with the loading time
    t ~ 1/v as ``(t/t_c)^n / (1 + (t/t_c)^n)``: a power law well above the saturation speed v_c
    (t << t_c), bounded by ``1 + (v_ref/v_c)^n`` at rest (consolidation under the contact ends).

    Parameters
    ----------
    speed_mps : float
        Speed v [m/s].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]).

    Returns
    -------
    float
        Creep factor [-].
    """
    n, v_c = spec.creep_exponent, spec.creep_saturation_speed_mps
    # math.pow: what ** gives for these non-negative bases, and native code under mypyc
    return (1.0 + math.pow(spec.reference_speed_mps / v_c, n)) / (1.0 + math.pow(abs(speed_mps) / v_c, n))


def sinkage_target(z_static_m: float, speed_mps: float, slip: float, spec: SoilSpec) -> float:
    """Sinkage the wheel tends to: static x creep x (1 + k_s |slip|), capped at ``sinkage_max_m``.

    Parameters
    ----------
    z_static_m : float
        Static sinkage [m] (``static_sinkage``).
    speed_mps : float
        Speed v [m/s].
    slip : float
        Slip [-].
    spec : SoilSpec
        The plant's soil constants (``plant.toml`` [soil]). Its ``slip_sinkage`` is k_s.

    Returns
    -------
    float
        Target sinkage [m].
    """
    z = z_static_m * creep_factor(speed_mps, spec) * (1.0 + spec.slip_sinkage * abs(slip))
    return spec.sinkage_max_m if spec.sinkage_max_m < z else z


def rut_resistance_coefficient(new_sinkage_m: float, diameter_m: float) -> float:
    """Resistance per unit load of a wheel climbing out of the rut it makes.

    A radial contact stress over the entry arc of a rut of depth z has its resultant inclined by half
    the entry angle theta, cos(theta) = 1 - 2 z / D, so R/W = tan(theta/2) = sqrt(z / (D - z)).

    Parameters
    ----------
    new_sinkage_m : float
        Rut depth z [m].
    diameter_m : float
        Wheel diameter D [m].

    Returns
    -------
    float
        R/W [-].
    """
    return math.sqrt(new_sinkage_m / (diameter_m - new_sinkage_m))


def step_resistance_coefficient(height_m: np.ndarray, diameter_m: float) -> np.ndarray:
    """Resistance per unit axle load of a rigid step of height h (stump, log).

    ``tan(theta)``, ``cos(theta) = 1 - 2 h / D``.

    Parameters
    ----------
    height_m : numpy.ndarray
        Step height h [m].
    diameter_m : float
        Wheel diameter D [m].

    Returns
    -------
    numpy.ndarray
        R/W [-].
    """
    cos_theta = 1.0 - 2.0 * height_m / diameter_m
    return np.sqrt(1.0 - cos_theta**2) / cos_theta


def traction(slip: float, capacity_n: float, slip_constant: float) -> float:
    """Gross traction at regularised slip s: ``T_max sign(s) (1 - exp(-|s| / s_j))``.

    Parameters
    ----------
    slip : float
        Regularised slip s [-].
    capacity_n : float
        Traction capacity T_max [N].
    slip_constant : float
        Slip constant s_j [-].

    Returns
    -------
    float
        Gross traction [N].
    """
    force = capacity_n * (1.0 - math.exp(-abs(slip) / slip_constant))
    return force if slip >= 0.0 else -force


def papers_model_soil(condition: str, overrides: dict[str, float]) -> TerrainProperties:
    """Check mode: the uniform soil of the papers' model.

    Parameters
    ----------
    condition : {'undrained', 'drained'}
        Terrain condition whose Table 1 means [SI] are used.
    overrides : dict of str to float
        Values (``k_p, m_m, c, phi, K_w, gamma``, SI) in place of the means.

    Returns
    -------
    TerrainProperties
        The soil, scalars.
    """
    mean = terrain_statistics(condition).mean
    return TerrainProperties(
        **{f.name: float(overrides.get(f.name, getattr(mean, f.name))) for f in fields(mean)}
    )


class PapersModelTraction:
    """Check mode: the traction of the papers' model (P2 Eq 31, primary reading) on a uniform soil.

    F(s) = T b(|s| / i_K) sign(s) (``model.identify.traction_model``), with T and i_K
    (``model.identify.lumped_soil_for_tyre``) fixed by the soil and the tyre's contact under the
    load. The plant reaches the papers' model only through ``model.identify``, and only here.

    Parameters
    ----------
    soil : TerrainProperties
        The uniform soil (scalars, SI).
    load_n : float
        Vehicle load W [N].
    contact : TyreContact
        The tyre's contact geometry under the load.
    """

    def __init__(self, soil: TerrainProperties, load_n: float, contact: TyreContact) -> None:
        self.soil = soil
        self.capacity_n, self.slip_scale = lumped_soil_for_tyre(
            soil, load_n, float(contact.deflection_m), float(contact.width_m)
        )

    def __call__(self, slip: float) -> float:
        """Vehicle traction [N] at the regularised slip ``slip``."""
        return float(traction_model(slip, self.capacity_n, self.slip_scale))

    def truth(self) -> dict[str, float]:
        """The soil the plant used and its lumped quantities (``truth.soil`` of the JSON).

        Returns
        -------
        dict of str to float
            The soil's fields, ``traction_capacity_n`` [N] and ``shear_slip_scale`` [-].
        """
        return {
            **{f.name: float(getattr(self.soil, f.name)) for f in fields(self.soil)},
            "traction_capacity_n": self.capacity_n,
            "shear_slip_scale": self.slip_scale,
        }
