"""Eqs 1-35 one by one: hand-built values from the equations and closed forms vs quadrature/roots."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from model import kinematics, load, pressure, resistance, traction
from model.errors import ParameterError
from model.parameters import terrain_statistics

D, B, DELTA = 1.2138, 0.429, 0.03
UNDR = terrain_statistics("undrained").mean
KP, MM = float(UNDR.k_p), float(UNDR.m_m)
DH = B * 0.3769 / (B + 0.3769)


def pg(z):  # Eq 1 written out
    return KP * z + 4.0 / DH * MM * z**2


# --- Eqs 1-2 -----------------------------------------------------------------------------------
def test_eq1_hand_value():
    assert pressure.ground_pressure(0.1, KP, MM, DH) == pytest.approx(224380 * 0.1 + 4 / DH * 27070 * 0.01)


def test_hydraulic_diameter_modes():
    assert pressure.hydraulic_diameter(0.4, 0.6) == pytest.approx(0.24)
    assert pressure.hydraulic_diameter(0.4, 0.6, "wong") == pytest.approx(0.48)
    with pytest.raises(ParameterError, match=r"dh_mode.*'x'"):
        pressure.hydraulic_diameter(0.4, 0.6, "x")


@pytest.mark.parametrize("p_pa", [1e3, 17e3, 40.2e3, 2e5])
def test_eq2_is_the_root_of_eq1(p_pa):
    root = brentq(lambda z: pg(z) - p_pa, 0, 10, xtol=1e-15)
    assert pressure.sinkage_eq2(p_pa, KP, MM, DH) == pytest.approx(root, rel=1e-12)


def test_eq2_printed_form_and_mat_free_limit():
    a = KP * DH / (4 * MM)
    printed = (-a + np.sqrt(a**2 + DH / MM * 40e3)) / 2
    assert pressure.sinkage_eq2(40e3, KP, MM, DH) == pytest.approx(printed, rel=1e-10)
    assert pressure.sinkage_eq2(40e3, KP, 0.0, DH) == pytest.approx(40e3 / KP)


# --- Eqs 3-21 ----------------------------------------------------------------------------------
def test_cycloid_half_turn():
    assert kinematics.cycloid_x(np.pi, 0.6) == pytest.approx(np.pi * 0.6)
    assert kinematics.cycloid_y(np.pi, 0.6) == pytest.approx(1.2)


def test_eq5_and_eqs6_to_9():
    u = kinematics.contact_projection(0.6, np.pi / 6, np.pi / 6)
    assert u == pytest.approx(0.6)
    assert kinematics.slip_displacement_eq5(u, 0.4) == pytest.approx(0.4)
    assert kinematics.rolling_radius(0.6, 0.25) == pytest.approx(0.45)
    assert kinematics.resultant_slip(0.1, 0.2) == pytest.approx(0.3)
    assert kinematics.slip_radius(0.6, 0.3) == pytest.approx(0.42)
    assert kinematics.slip_displacement(0.6, 1.0, 0.0, 0.4) == pytest.approx(0.4)  # Eq 9


def test_eq10_zeroes_eq8():
    phi, h = 0.9, 0.377
    i_rd = kinematics.slip_from_angle(h, D / 2, phi)
    assert kinematics.slip_displacement(D / 2, phi, i_rd, h) == pytest.approx(0.0, abs=1e-15)


def test_eq11_and_inverse():
    h = kinematics.contact_length(DELTA, D)
    assert h == pytest.approx(2 * np.sqrt(DELTA * (D - DELTA)))
    assert kinematics.deflection_for_length(h, D) == pytest.approx(DELTA, rel=1e-12)
    with pytest.raises(ParameterError, match="contact_length_m"):
        kinematics.deflection_for_length(1.5, D)


def test_eqs15_to_17_geometry():
    z0 = 0.15
    assert kinematics.rim_abscissa(z0, z0, DELTA, D) == pytest.approx(kinematics.contact_length(DELTA, D) / 2)
    assert kinematics.x_full(DELTA, D) == pytest.approx(np.sqrt(DELTA * (D - DELTA)))
    s = z0 / 2 + DELTA
    assert kinematics.x_half(z0, DELTA, D) == pytest.approx(np.sqrt(s * (D - s)))
    # the rim point lies on the circle of radius D/2 centred D/2 - (z0 + delta) above the surface
    x = kinematics.rim_abscissa(0.0, z0, DELTA, D)
    assert x**2 + (D / 2 - (z0 + DELTA)) ** 2 == pytest.approx((D / 2) ** 2)


def test_eqs12_13_angles():
    h = kinematics.contact_length(DELTA, D)
    assert kinematics.entry_angle(D / 4, D) == pytest.approx(np.pi / 6)
    assert kinematics.exit_angle(h, D) == pytest.approx(np.arcsin(h / D))
    assert kinematics.exit_angle(h, D, "printed") == pytest.approx(np.arcsin(h / (2 * D)))
    with pytest.raises(ParameterError, match="exit_mode"):
        kinematics.exit_angle(h, D, "nope")


def test_eq20_written_out():
    z0 = 0.135
    h = kinematics.contact_length(DELTA, D)
    phi = np.arcsin(2 * kinematics.x_half(z0, DELTA, D) / D) + np.arcsin(h / D)
    assert kinematics.kinematic_slip(z0, DELTA, D) == pytest.approx(1 - h / (D * phi))


def test_eq21_floor_and_independent_of_sinkage():
    deltas = np.linspace(0.001, 0.3, 200)
    i21 = kinematics.kinematic_slip(np.array([[0.05], [0.25]]), deltas, D, "eq21")
    assert np.all(i21 >= 0.5) and np.allclose(i21[0], i21[1])
    printed = kinematics.kinematic_slip(0.1, deltas, D, "eq21", "printed")
    assert np.all(printed >= 1 / 3) and np.all(printed < i21[0])
    with pytest.raises(ParameterError, match="kinematic"):
        kinematics.kinematic_slip(0.1, DELTA, D, "eq22")


# --- Eqs 22-28 ---------------------------------------------------------------------------------
Z0S = [0.02, 0.10, 0.24]


@pytest.mark.parametrize("z0", Z0S)
def test_corrected_eq27_is_eq23_quadrature(z0):
    f = quad(lambda z: B * np.sqrt(D) / (2 * np.sqrt(z0 + DELTA - z)) * KP * z, 0, z0)[0]
    assert load.w_bc_kp(z0, DELTA, B, D, KP) == pytest.approx(f, rel=1e-10)


@pytest.mark.parametrize("z0", Z0S)
def test_eq25_with_mat_is_eq23_quadrature(z0):
    f = quad(lambda z: B * np.sqrt(D) / (2 * np.sqrt(z0 + DELTA - z)) * pg(z), 0, z0)[0]
    both = load.arc_load(z0, DELTA, B, D, KP, MM, DH, "corrected_mm")
    assert both == pytest.approx(f, rel=1e-10)


@pytest.mark.parametrize("z0", Z0S)
def test_exact_w_bc_is_eq22_over_the_eq15_arc(z0):
    def dxdz(z):
        s = z0 + DELTA - z
        return (D - 2 * s) / (2 * np.sqrt(s * (D - s)))

    f = quad(lambda z: B * pg(z) * dxdz(z), 0, z0)[0]
    assert load.arc_load(z0, DELTA, B, D, KP, MM, DH, "exact") == pytest.approx(f, rel=1e-9)
    # dropping -s^2 (Eq 23) overestimates the exact arc load
    assert load.arc_load(z0, DELTA, B, D, KP, MM, DH, "corrected_mm") > f


def test_printed_eq27_is_negative():
    z0 = np.linspace(0.001, D / 2 - DELTA, 200)
    assert np.all(load.arc_load(z0, DELTA, B, D, KP, MM, DH, "printed") < 0)
    assert np.all(load.w_bc_kp(z0, DELTA, B, D, KP) > 0)


def test_arc_load_bad_mode():
    with pytest.raises(ParameterError, match=r"w_bc.*'wrong'"):
        load.arc_load(0.1, DELTA, B, D, KP, MM, DH, "wrong")


@pytest.mark.parametrize("mode", ["corrected", "corrected_mm", "exact"])
def test_eq28_sinkage_balances_the_load(mode):
    h = kinematics.contact_length(DELTA, D)
    w = 6500.0
    z0 = load.sinkage_eq28(w, DELTA, B, D, h, KP, MM, DH, mode)
    assert load.vertical_load(z0, DELTA, B, D, h, KP, MM, DH, mode) == pytest.approx(w, rel=1e-9)
    root = brentq(lambda z: float(load.vertical_load(z, DELTA, B, D, h, KP, MM, DH, mode)) - w, 1e-9, 0.5)
    assert z0 == pytest.approx(root, rel=1e-8)
    assert z0 < pressure.sinkage_eq2(w / (B * h), KP, MM, DH)  # W_BC > 0 carries part of the load


def test_eq28_no_root_is_nan():
    h = kinematics.contact_length(DELTA, D)
    assert np.isnan(load.sinkage_eq28(1e7, DELTA, B, D, h, KP, MM, DH))


# --- Eqs 29-31 ---------------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["wong_peaked", "janosi"])
@pytest.mark.parametrize("slip", [1e-6, 0.01, 0.2, 1.0])
def test_eq29_closed_form_is_quadrature(law, slip):
    stress = {"wong_peaked": traction.shear_stress_peaked, "janosi": traction.shear_stress_janosi}[law]
    length, k, c, sigma, phi = 0.5, 0.0119, 1360.0, 30e3, 0.41
    tau_max = c + sigma * np.tan(phi)
    f = quad(lambda x: B * stress(slip * x, k, tau_max), 0, length, epsabs=0, epsrel=1e-13)[0]
    closed = traction.shear_force(slip, B, length, c, sigma, phi, k, law)
    assert closed == pytest.approx(f, rel=1e-9)


def test_eq31_bracket_as_printed_and_limits():
    u = np.array([0.5, 3.0, 40.0])
    k_over = 1 / u
    printed = k_over * np.e - (1 + k_over) * np.exp(1 - u)
    assert np.allclose(traction.peaked_bracket(u), printed, rtol=1e-13)
    assert traction.peaked_bracket(1e3) == pytest.approx(np.e / 1e3)
    # series branch joins the closed form
    lo, hi = traction.peaked_bracket(np.nextafter(1e-3, 0)), traction.peaked_bracket(1e-3)
    assert lo == pytest.approx(hi, rel=1e-9)
    assert traction.janosi_bracket(np.nextafter(1e-3, 0)) == pytest.approx(
        traction.janosi_bracket(1e-3), rel=1e-9
    )
    with pytest.raises(ParameterError, match="shear"):
        traction.shear_bracket(1.0, "mohr")


def test_eq31_divides_eq29_by_sin_entry():
    args = (0.2, B, 0.5, 1360.0, 30e3, 0.41, 0.0119)
    assert traction.tractive_effort_eq31(*args, 0.5) == pytest.approx(
        traction.shear_force(*args) / np.sin(0.5)
    )
    assert traction.traction_area(B, 0.4, 0.3) == pytest.approx(B * 0.5)


def test_janosi_is_monotonic_peaked_is_not():
    j = np.linspace(0, 0.1, 500)
    assert np.all(np.diff(traction.shear_stress_janosi(j, 0.012, 1.0)) > 0)
    peaked = traction.shear_stress_peaked(j, 0.012, 1.0)
    assert peaked.max() == pytest.approx(1.0, rel=1e-4) and peaked[-1] < 0.5


# --- Eqs 32-35 ---------------------------------------------------------------------------------
@pytest.mark.parametrize("z0", Z0S)
def test_eq33_is_eq32_quadrature(z0):
    f = 2 * B * quad(pg, 0, z0)[0]
    assert resistance.compaction(z0, B, KP, MM, DH) == pytest.approx(f, rel=1e-12)
    assert resistance.compaction(z0, B, KP, MM, DH, n_ruts=1) == pytest.approx(f / 2, rel=1e-12)


def test_eq34_hand_value():
    z0, gamma, c, phi = 0.135, 1529.8, 1360.0, np.radians(23.78)
    t = np.tan(np.radians(45) + phi / 2)
    assert resistance.bulldozing(z0, B, gamma, c, phi) == pytest.approx(
        2 * B * (gamma * z0**2 * t**2 + c * z0 * t)
    )


def test_eq35_hand_value_and_constants():
    p, h, ke = 40.2e3, 0.3021, 15.0
    alpha = np.degrees(np.arccos((D - 2 * DELTA) / D))
    eps = 1 - np.exp(-ke * DELTA / h)
    expected = (
        3.58
        * B
        * D**2
        * p
        * eps
        * (0.035 * alpha - np.sin(np.radians(2 * alpha)))
        / (alpha * (D - 2 * DELTA))
    )
    assert resistance.tyre_deformation(p, B, D, DELTA, h, ke) == pytest.approx(expected)
    wong = resistance.tyre_deformation(p, B, D, DELTA, h, ke, 3.581, 0.0349)
    assert 0 < wong < expected
