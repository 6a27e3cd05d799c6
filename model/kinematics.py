"""P2 Eqs 3-21 (P1 Eqs 3-20): kinematics of the rolling, deflected tyre and its kinematic slip.

Symbols: R0 = D/2 tyre radius [m]; phi central angle [rad]; H contact length of the flat [m];
delta tyre deflection [m]; z0 sinkage [m]; z depth of the normal-force point D on the arc BC [m];
slips as fractions (P2 writes "x 100 %" inside the formulas, A10).
Reference: P2 Sect 2.3 and Figs 1-3.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from model.errors import ParameterError


def cycloid_x(phi_rad: ArrayLike, radius_m: ArrayLike) -> np.ndarray:
    """Eq 3: x = R0 (phi - sin phi) [m] of a rim point of a wheel rolling without slip."""
    phi = np.asarray(phi_rad, dtype=float)
    return np.asarray(radius_m) * (phi - np.sin(phi))


def cycloid_y(phi_rad: ArrayLike, radius_m: ArrayLike) -> np.ndarray:
    """Eq 4: y = R0 (1 - cos phi) [m] of a rim point of a wheel rolling without slip."""
    return np.asarray(radius_m) * (1.0 - np.cos(np.asarray(phi_rad, dtype=float)))


def contact_projection(radius_m: ArrayLike, entry_rad: ArrayLike, exit_rad: ArrayLike) -> np.ndarray:
    """Eq 5: U = R1 sin(phi_1) + R1 sin(phi_2) [m], the horizontal projection of the contact arc."""
    return np.asarray(radius_m) * (np.sin(entry_rad) + np.sin(exit_rad))


def slip_displacement_eq5(projection_m: ArrayLike, contact_length_m: ArrayLike) -> np.ndarray:
    """Eq 5: x = U - H/2 [m]."""
    return np.asarray(projection_m) - np.asarray(contact_length_m) / 2.0


def rolling_radius(radius_m: ArrayLike, slip_rd: ArrayLike) -> np.ndarray:
    """Eq 6: R_z = R0 (1 - i_rd) [m], the radius of rolling under the terrain-induced slip i_rd."""
    return np.asarray(radius_m) * (1.0 - np.asarray(slip_rd))


def resultant_slip(slip: ArrayLike, slip_rd: ArrayLike) -> np.ndarray:
    """Eq 7: i_r = i + i_rd (the product i i_rd neglected, as P2 does)."""
    return np.asarray(slip, dtype=float) + np.asarray(slip_rd)


def slip_radius(radius_m: ArrayLike, slip_r: ArrayLike) -> np.ndarray:
    """Eq 7: R_i = R0 (1 - i_r) [m]."""
    return np.asarray(radius_m) * (1.0 - np.asarray(slip_r))


def slip_displacement(
    radius_m: ArrayLike, phi_rad: ArrayLike, slip_r: ArrayLike, contact_length_m: ArrayLike
):
    """Eq 8: x = R0 phi (1 - i_r) - H/2 [m]; with i_r = 0 it is Eq 9's x0 = R0 phi - H/2."""
    return (
        np.asarray(radius_m) * np.asarray(phi_rad) * (1.0 - np.asarray(slip_r))
        - np.asarray(contact_length_m) / 2
    )


def slip_from_angle(contact_length_m: ArrayLike, radius_m: ArrayLike, phi_rad: ArrayLike) -> np.ndarray:
    """Eq 10: i_rd = 1 - H / (2 R0 phi), the slip at which Eq 8's displacement is zero."""
    return 1.0 - np.asarray(contact_length_m) / (2.0 * np.asarray(radius_m) * np.asarray(phi_rad))


def contact_length(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Eq 11: H = 2 sqrt(delta (D - delta)) [m], the chord of the flat of a tyre deflected by delta."""
    delta = np.asarray(deflection_m, dtype=float)
    return 2.0 * np.sqrt(delta * (np.asarray(diameter_m) - delta))


def deflection_for_length(contact_length_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Inverse of Eq 11: delta = (D - sqrt(D^2 - H^2)) / 2 [m] (the root with delta <= D/2)."""
    h, d = np.asarray(contact_length_m, dtype=float), np.asarray(diameter_m, dtype=float)
    if np.any(h > d):
        raise ParameterError(f"contact_length_m: must be <= D = {float(np.max(d))} m, got {float(np.max(h))}")
    return h**2 / (2.0 * (d + np.sqrt(d**2 - h**2)))  # = (D - sqrt(D^2 - H^2)) / 2 without cancellation


def rim_abscissa(z_m: ArrayLike, sinkage_m: ArrayLike, deflection_m: ArrayLike, diameter_m: ArrayLike):
    """Eq 15: x = sqrt(s (D - s)) [m], s = z0 + delta - z, of the rim point at depth z on the arc BC.

    z = 0 is the entry point at the terrain surface; z = z0 gives x = H/2 (the end of the flat).
    """
    s = np.asarray(sinkage_m) + np.asarray(deflection_m) - np.asarray(z_m)
    return np.sqrt(s * (np.asarray(diameter_m) - s))


def x_half(sinkage_m: ArrayLike, deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Eq 16: x = sqrt((z0/2 + delta)(D - z0/2 - delta)) [m], Eq 15 at the slip sinkage z = z0/2."""
    return rim_abscissa(np.asarray(sinkage_m) / 2.0, sinkage_m, deflection_m, diameter_m)


def x_full(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Eq 17: x = sqrt(delta (D - delta)) = H/2 [m], Eq 15 at the slip sinkage z = z0."""
    return contact_length(deflection_m, diameter_m) / 2.0


def entry_angle(x_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Eq 12: phi_1 = asin(2 x / D) [rad]."""
    return np.arcsin(2.0 * np.asarray(x_m) / np.asarray(diameter_m))


def exit_angle(contact_length_m: ArrayLike, diameter_m: ArrayLike, mode: str = "geometric") -> np.ndarray:
    """Eq 13: exit angle phi_2 [rad].

    ``"geometric"``: asin(H/D), the angle of the rear end of the flat (sin phi_2 = (H/2)/R0), which
    is what Eq 21 substitutes; ``"printed"``: asin(H/(2D)) as Eqs 13, 14, 18, 19 print it (A11).
    """
    divisors = {"geometric": 1.0, "printed": 2.0}
    if mode not in divisors:
        raise ParameterError(f"exit_mode: unknown value {mode!r} (expected one of {', '.join(divisors)})")
    return np.arcsin(np.asarray(contact_length_m) / (divisors[mode] * np.asarray(diameter_m)))


def total_angle(entry_rad: ArrayLike, exit_rad: ArrayLike) -> np.ndarray:
    """Eqs 14, 18, 19: phi = phi_1 + phi_2 [rad]."""
    return np.asarray(entry_rad) + np.asarray(exit_rad)


def kinematic_slip(
    sinkage_m: ArrayLike,
    deflection_m: ArrayLike,
    diameter_m: ArrayLike,
    branch: str = "eq20",
    exit_mode: str = "geometric",
) -> np.ndarray:
    """Eqs 20-21: kinematic slip i_rd = 1 - (H/D) / (phi_1 + phi_2) (Eq 10 with Eq 18 or 19).

    ``"eq20"``: phi_1 from x of Eq 16 (slip sinkage z = z0/2); ``"eq21"``: from Eq 17 (z = z0),
    which makes i_rd independent of z0. Note (A13): with the geometric exit angle Eq 21 is >= 0.5
    for every delta, so the paper's iteration over i_rd = 10-100 % has no solution below that.
    """
    h = contact_length(deflection_m, diameter_m)
    if branch == "eq20":
        x = x_half(sinkage_m, deflection_m, diameter_m)
    elif branch == "eq21":
        x = np.broadcast_to(x_full(deflection_m, diameter_m), np.broadcast(sinkage_m, h).shape)
    else:
        raise ParameterError(f"kinematic: unknown value {branch!r} (expected one of eq20, eq21)")
    phi = total_angle(entry_angle(x, diameter_m), exit_angle(h, diameter_m, exit_mode))
    return slip_from_angle(h, np.asarray(diameter_m) / 2.0, phi)
