"""The façade of the papers' model: contact geometry, prediction at a slip, mobility, variability.

The logger and the plant's tests call these names; everything is SI (N, Pa, m, rad, slip as a
fraction) and vectorised by numpy broadcasting: ``slip`` broadcasts against the terrain's arrays
(pass ``slip[:, None]`` with station arrays for a slip x station grid).
Reference: P2 = Ataur et al., Open Transportation Journal 3 (2009), Eqs 1-35; readings in
``docs/model.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cache

import numpy as np
from numpy.typing import ArrayLike

from model import kinematics, load, pressure, resistance, traction
from model.errors import ParameterError
from model.parameters import Limits, TerrainProperties, tyre
from model.parameters import limits as default_limits
from model.reading import PRIMARY, Reading
from model.tomlfile import read_packaged_toml

VERDICTS = ("mobile", "at_risk", "immobile")


@cache
def model_constants() -> dict:
    """``model/data/model.toml``: the model's constants that are not in the papers' tables.

    Returns
    -------
    dict
        The parsed TOML (read once, cached).
    """
    return read_packaged_toml("model", "data/model.toml")


@dataclass(frozen=True)
class Contact:
    """One loaded contact patch of the 16.9-24 tyre, SI units.

    Parameters
    ----------
    B : float
        Contact width B [m].
    D : float
        Tyre diameter D [m].
    delta : float
        Tyre deflection delta [m].
    H : float
        Contact length H (Eq 11) [m].
    D_h : float
        Hydraulic diameter D_h (Eq 1, ``Reading.dh_mode``) [m].
    n_patches : int
        Patches sharing the vehicle load.
    load_n : float
        Vehicle load W [N].
    load_per_patch_n : float
        Patch load W_s = W / n_patches [N].
    section_height_m : float
        Section height h of Eq 35 [m].
    k_e : float
        Eq 35's construction factor k_e [-].
    """

    B: float
    D: float
    delta: float
    H: float
    D_h: float
    n_patches: int
    load_n: float
    load_per_patch_n: float
    section_height_m: float
    k_e: float

    @property
    def contact_pressure_pa(self) -> float:
        """P_vc = W_s / (B H) [Pa], the vehicle's ground contact pressure (A3)."""
        return self.load_per_patch_n / (self.B * self.H)

    def as_dict(self) -> dict[str, float | int]:
        """The geometry with unit-suffixed names (for JSON output).

        Returns
        -------
        dict
            The fields keyed ``B_m``, ``D_m``, ``delta_m``, ``H_m``, ``D_h_m``, ``n_patches``, ``load_n``,
            ``load_per_patch_n``, ``section_height_m`` and ``k_e``.
        """
        return {
            "B_m": self.B,
            "D_m": self.D,
            "delta_m": self.delta,
            "H_m": self.H,
            "D_h_m": self.D_h,
            "n_patches": self.n_patches,
            "load_n": self.load_n,
            "load_per_patch_n": self.load_per_patch_n,
            "section_height_m": self.section_height_m,
            "k_e": self.k_e,
        }


def contact_geometry(
    load_n: float, deflection_m: float, width_m: float | None = None, reading: Reading = PRIMARY
) -> Contact:
    """Contact patch of one tyre deflected by ``deflection_m`` under ``load_n`` / ``reading.n_share``.

    Parameters
    ----------
    load_n : float
        Vehicle load W [N], > 0.
    deflection_m : float
        Tyre deflection delta [m], in (0, D/2).
    width_m : float, optional
        Contact width B [m], > 0; default the tyre's nominal section width (0.429 m, A7).
    reading : Reading, default PRIMARY
        Reading of the papers' model (``dh_mode``, ``n_share``).

    Returns
    -------
    Contact
        The patch's geometry, H from Eq 11 and D_h from Eq 1.

    Raises
    ------
    ParameterError
        For load <= 0, deflection outside (0, D/2) or width <= 0.
    """
    t = tyre()
    width = t.width_m if width_m is None else float(width_m)
    load_n, deflection_m = float(load_n), float(deflection_m)
    if not load_n > 0:
        raise ParameterError(f"load: must be > 0 N, got {load_n} N")
    if not 0 < deflection_m < t.diameter_m / 2:
        raise ParameterError(f"deflection: must be in (0, D/2 = {t.diameter_m / 2} m), got {deflection_m} m")
    if not width > 0:
        raise ParameterError(f"width: must be > 0 m, got {width} m")
    h = float(kinematics.contact_length(deflection_m, t.diameter_m))
    return Contact(
        B=width,
        D=t.diameter_m,
        delta=deflection_m,
        H=h,
        D_h=float(pressure.hydraulic_diameter(width, h, reading.dh_mode)),
        n_patches=reading.n_share,
        load_n=load_n,
        load_per_patch_n=load_n / reading.n_share,
        section_height_m=t.section_height_m,
        k_e=t.k_e,
    )


@dataclass(frozen=True)
class Prediction:
    """The model at each (slip, terrain point), arrays of one broadcast shape, SI units.

    Parameters
    ----------
    contact_pressure_pa : numpy.ndarray
        Contact pressure P_vc = W_s/(BH) [Pa].
    terrain_pressure_pa : numpy.ndarray
        Eq 1 at the critical sinkage [Pa].
    sinkage_m : numpy.ndarray
        Sinkage z0 (Eq 2 or Eq 28) [m].
    kinematic_slip : numpy.ndarray
        Kinematic slip of Eq 20 (or 21) (fraction).
    tractive_force_n : numpy.ndarray
        Vehicle total, the sum over the loaded patches (Eq 31 or 29) [N].
    compaction_n : numpy.ndarray
        Compaction resistance, Eq 33 [N].
    bulldozing_n : numpy.ndarray
        Bulldozing resistance, Eq 34 [N].
    tyre_deformation_n : numpy.ndarray
        Tyre deformation resistance, Eq 35 summed over the tyres [N].
    total_resistance_n : numpy.ndarray
        Sum of the three resistances [N].
    w_bc_n : numpy.ndarray
        Load on one arc BC (Eqs 22-27) [N].
    entry_angle_rad : numpy.ndarray
        Entry angle phi_1 (Eq 12) of Eq 31 [rad].
    traction_length_m : numpy.ndarray
        Traction length L_t [m].
    """

    contact_pressure_pa: np.ndarray
    terrain_pressure_pa: np.ndarray
    sinkage_m: np.ndarray
    kinematic_slip: np.ndarray
    tractive_force_n: np.ndarray
    compaction_n: np.ndarray
    bulldozing_n: np.ndarray
    tyre_deformation_n: np.ndarray
    total_resistance_n: np.ndarray
    w_bc_n: np.ndarray
    entry_angle_rad: np.ndarray
    traction_length_m: np.ndarray


def check_slip(slip: ArrayLike) -> np.ndarray:
    """Slip as a float array, refused outside (0, 1] (NaN passes).

    Parameters
    ----------
    slip : array_like
        Slip i (fraction).

    Returns
    -------
    numpy.ndarray
        ``slip`` as floats.

    Raises
    ------
    ParameterError
        Naming the first value outside (0, 1].
    """
    s = np.asarray(slip, dtype=float)
    bad = (s <= 0.0) | (s > 1.0)
    if bad.any():
        raise ParameterError(f"slip: must be in (0, 1], got {float(s[bad].flat[0])!r}")
    return s


def _check_terrain(terrain: TerrainProperties) -> None:
    rules = {"k_p": 0.0, "K_w": 0.0}  # strictly positive
    for f in fields(TerrainProperties):
        values = np.asarray(getattr(terrain, f.name), dtype=float)
        bad = ~(values > 0.0) if f.name in rules else ~(values >= 0.0)
        if f.name == "phi":
            bad |= values >= np.pi / 2
        if bad.any():
            raise ParameterError(f"terrain.{f.name}: impossible value {float(values[bad].flat[0])!r}")


def _traction_x(reading: Reading, sinkage_m, contact: Contact) -> np.ndarray:
    if reading.x_mode == "half":
        return kinematics.x_half(sinkage_m, contact.delta, contact.D)
    if reading.x_mode == "full":
        return np.broadcast_to(kinematics.x_full(contact.delta, contact.D), np.shape(sinkage_m))
    return kinematics.rim_abscissa(0.0, sinkage_m, contact.delta, contact.D)


def predict(
    slip: ArrayLike, terrain: TerrainProperties, contact: Contact, reading: Reading = PRIMARY
) -> Prediction:
    """The papers' model at ``slip`` on ``terrain`` for one ``contact`` patch geometry (P2 Eqs 1-35).

    Parameters
    ----------
    slip : array_like
        Slip i in (0, 1] (fraction; NaN gives NaN), broadcast against the terrain's arrays.
    terrain : TerrainProperties
        Peat properties at one or more points.
    contact : Contact
        Geometry of one contact patch.
    reading : Reading, default PRIMARY
        Reading of the papers' model.

    Returns
    -------
    Prediction
        Every quantity of the model, arrays of the broadcast shape.

    Raises
    ------
    ParameterError
        For a slip outside (0, 1] or an impossible terrain property.
    """
    s = check_slip(slip)
    _check_terrain(terrain)
    k_p, m_m, c, phi, k_w, gamma = (
        np.asarray(getattr(terrain, f.name), dtype=float) for f in fields(TerrainProperties)
    )
    shape = np.broadcast_shapes(s.shape, k_p.shape, m_m.shape, c.shape, phi.shape, k_w.shape, gamma.shape)
    w_s, p_vc = contact.load_per_patch_n, contact.contact_pressure_pa
    geometry = (contact.delta, contact.B, contact.D)

    if reading.sinkage == "eq2":
        z0 = pressure.sinkage_eq2(p_vc, k_p, m_m, contact.D_h)
    else:
        z0 = load.sinkage_eq28(w_s, *geometry, contact.H, k_p, m_m, contact.D_h, reading.w_bc)
    w_bc = load.arc_load(z0, *geometry, k_p, m_m, contact.D_h, reading.w_bc)

    x = _traction_x(reading, z0, contact)
    entry = kinematics.entry_angle(x, contact.D)
    area = traction.traction_area(contact.B, contact.H, x)
    sigma = (w_s if reading.sigma_load == "patch" else contact.load_n) / area
    length = area / contact.B
    if reading.traction == "eq31":
        per_patch = traction.tractive_effort_eq31(
            s, contact.B, length, c, sigma, phi, k_w, entry, reading.shear
        )
    else:
        per_patch = traction.shear_force(s, contact.B, length, c, sigma, phi, k_w, reading.shear)

    compaction = resistance.compaction(z0, contact.B, k_p, m_m, contact.D_h, reading.n_ruts)
    bulldozing = resistance.bulldozing(z0, contact.B, gamma, c, phi, reading.n_ruts)
    rh = model_constants()["tyre_deformation"][reading.rh_constants]
    tyre_def = contact.n_patches * resistance.tyre_deformation(
        pressure.ground_pressure(z0, k_p, m_m, contact.D_h),
        contact.B,
        contact.D,
        contact.delta,
        contact.section_height_m,
        contact.k_e,
        rh["coefficient"],
        rh["alpha_factor"],
    )

    def full(a) -> np.ndarray:
        return np.array(np.broadcast_to(a, shape), dtype=float)

    return Prediction(
        contact_pressure_pa=full(p_vc),
        terrain_pressure_pa=full(pressure.ground_pressure(reading.critical_sinkage_m, k_p, m_m, contact.D_h)),
        sinkage_m=full(z0),
        kinematic_slip=full(
            kinematics.kinematic_slip(z0, contact.delta, contact.D, reading.kinematic, reading.exit_mode)
        ),
        tractive_force_n=full(contact.n_patches * per_patch),
        compaction_n=full(compaction),
        bulldozing_n=full(bulldozing),
        tyre_deformation_n=full(tyre_def),
        total_resistance_n=full(compaction + bulldozing + tyre_def),
        w_bc_n=full(w_bc),
        entry_angle_rad=full(entry),
        traction_length_m=full(length),
    )


def traction_curve(
    slip: ArrayLike, terrain: TerrainProperties, contact: Contact, reading: Reading = PRIMARY
) -> np.ndarray:
    """Vehicle tractive force F(i) (``predict(...).tractive_force_n``).

    Parameters
    ----------
    slip : array_like
        Slip i in (0, 1] (fraction).
    terrain : TerrainProperties
        Peat properties at one or more points.
    contact : Contact
        Geometry of one contact patch.
    reading : Reading, default PRIMARY
        Reading of the papers' model.

    Returns
    -------
    numpy.ndarray
        Tractive force F [N].
    """
    return predict(slip, terrain, contact, reading).tractive_force_n


@dataclass(frozen=True)
class Mobility:
    """Mobility checks and verdict per point (bool / str arrays of the prediction's shape).

    Rule: ``"immobile"`` if the sinkage reaches the ground clearance or the tractive force does not
    exceed the total motion resistance; else ``"at_risk"`` if the sinkage reaches the critical
    sinkage (``Reading.critical_sinkage_m``), the contact pressure exceeds the critical pressure
    (17 kPa) or the slip exceeds the critical slip (40 %); else ``"mobile"``. NaN inputs fail
    their check.

    Parameters
    ----------
    sinkage_ok : numpy.ndarray
        Sinkage below the critical sinkage.
    clearance_ok : numpy.ndarray
        Sinkage below the ground clearance.
    pressure_ok : numpy.ndarray
        Contact pressure at most the critical pressure.
    slip_ok : numpy.ndarray
        Slip at most the critical slip.
    traction_ok : numpy.ndarray
        Tractive force above the total motion resistance.
    verdict : numpy.ndarray
        ``"mobile"``, ``"at_risk"`` or ``"immobile"``.
    """

    sinkage_ok: np.ndarray
    clearance_ok: np.ndarray
    pressure_ok: np.ndarray
    slip_ok: np.ndarray
    traction_ok: np.ndarray
    verdict: np.ndarray


def mobility(
    prediction: Prediction, slip: ArrayLike, limits: Limits | None = None, reading: Reading = PRIMARY
) -> Mobility:
    """Mobility verdict of a prediction at the operating slip.

    Parameters
    ----------
    prediction : Prediction
        The model's prediction.
    slip : array_like
        Operating slip i (fraction), broadcast to the prediction's shape.
    limits : Limits, optional
        Mobility limits; default the papers' (``model.parameters.limits()``).
    reading : Reading, default PRIMARY
        Gives the critical sinkage; the one the prediction was made with.

    Returns
    -------
    Mobility
        The checks and the verdict per point.
    """
    limits = default_limits() if limits is None else limits
    z0 = prediction.sinkage_m
    s = np.broadcast_to(np.asarray(slip, dtype=float), z0.shape)
    sinkage_ok = z0 < reading.critical_sinkage_m
    clearance_ok = z0 < limits.ground_clearance_m
    pressure_ok = prediction.contact_pressure_pa <= limits.critical_pressure_pa
    slip_ok = s <= limits.critical_slip
    traction_ok = prediction.tractive_force_n > prediction.total_resistance_n
    at_risk = ~(sinkage_ok & pressure_ok & slip_ok)
    verdict = np.where(~(clearance_ok & traction_ok), "immobile", np.where(at_risk, "at_risk", "mobile"))
    return Mobility(sinkage_ok, clearance_ok, pressure_ok, slip_ok, traction_ok, verdict)


def variability_pct(measured: ArrayLike, predicted: ArrayLike) -> float:
    """Variability of the predicted over the measured data, P2 Sect 4's 19.2 % / 23 %.

    Defined as 100 mean|F_pred - F_meas| / mean F_meas over the pairs where both are finite (the
    papers do not define it).

    Parameters
    ----------
    measured : array_like
        Measured values F_meas.
    predicted : array_like
        Predicted values F_pred, of the shape of ``measured``.

    Returns
    -------
    float
        Variability [%]; NaN when no pair is finite or the measured mean is 0.

    Raises
    ------
    ParameterError
        If the shapes differ.
    """
    m = np.asarray(measured, dtype=float)
    p = np.asarray(predicted, dtype=float)
    if m.shape != p.shape:
        raise ParameterError(f"predicted: shape {p.shape} does not match measured {m.shape}")
    ok = np.isfinite(m) & np.isfinite(p)
    if not ok.any() or np.mean(m[ok]) == 0:
        return float("nan")
    return float(100.0 * np.mean(np.abs(p[ok] - m[ok])) / np.mean(m[ok]))
