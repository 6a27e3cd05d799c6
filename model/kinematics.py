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
    """Abscissa of a rim point of a wheel rolling without slip (P2 Eq 3).

    x = R0 (phi - sin phi).

    Parameters
    ----------
    phi_rad : array_like
        Central angle phi [rad].
    radius_m : array_like
        Tyre radius R0 [m].

    Returns
    -------
    numpy.ndarray
        Abscissa x [m].
    """
    phi = np.asarray(phi_rad, dtype=float)
    return np.asarray(radius_m) * (phi - np.sin(phi))


def cycloid_y(phi_rad: ArrayLike, radius_m: ArrayLike) -> np.ndarray:
    """Ordinate of a rim point of a wheel rolling without slip (P2 Eq 4).

    y = R0 (1 - cos phi).

    Parameters
    ----------
    phi_rad : array_like
        Central angle phi [rad].
    radius_m : array_like
        Tyre radius R0 [m].

    Returns
    -------
    numpy.ndarray
        Ordinate y [m].
    """
    return np.asarray(radius_m) * (1.0 - np.cos(np.asarray(phi_rad, dtype=float)))


def contact_projection(radius_m: ArrayLike, entry_rad: ArrayLike, exit_rad: ArrayLike) -> np.ndarray:
    """Horizontal projection of the contact arc (P2 Eq 5).

    U = R1 sin(phi_1) + R1 sin(phi_2).

    Parameters
    ----------
    radius_m : array_like
        Radius R1 [m].
    entry_rad : array_like
        Entry angle phi_1 [rad].
    exit_rad : array_like
        Exit angle phi_2 [rad].

    Returns
    -------
    numpy.ndarray
        Projection U [m].
    """
    return np.asarray(radius_m) * (np.sin(entry_rad) + np.sin(exit_rad))


def slip_displacement_eq5(projection_m: ArrayLike, contact_length_m: ArrayLike) -> np.ndarray:
    """Slip displacement from the contact arc's projection (P2 Eq 5).

    x = U - H/2.

    Parameters
    ----------
    projection_m : array_like
        Horizontal projection U of the contact arc [m].
    contact_length_m : array_like
        Contact length H of the flat [m].

    Returns
    -------
    numpy.ndarray
        Displacement x [m].
    """
    return np.asarray(projection_m) - np.asarray(contact_length_m) / 2.0


def rolling_radius(radius_m: ArrayLike, slip_rd: ArrayLike) -> np.ndarray:
    """Radius of rolling under the terrain-induced slip i_rd (P2 Eq 6).

    R_z = R0 (1 - i_rd).

    Parameters
    ----------
    radius_m : array_like
        Tyre radius R0 [m].
    slip_rd : array_like
        Terrain-induced slip i_rd (fraction).

    Returns
    -------
    numpy.ndarray
        Rolling radius R_z [m].
    """
    return np.asarray(radius_m) * (1.0 - np.asarray(slip_rd))


def resultant_slip(slip: ArrayLike, slip_rd: ArrayLike) -> np.ndarray:
    """Resultant slip (P2 Eq 7).

    i_r = i + i_rd, the product i i_rd neglected, as P2 does.

    Parameters
    ----------
    slip : array_like
        Slip i (fraction).
    slip_rd : array_like
        Terrain-induced slip i_rd (fraction).

    Returns
    -------
    numpy.ndarray
        Resultant slip i_r (fraction).
    """
    return np.asarray(slip, dtype=float) + np.asarray(slip_rd)


def slip_radius(radius_m: ArrayLike, slip_r: ArrayLike) -> np.ndarray:
    """Radius under the resultant slip (P2 Eq 7).

    R_i = R0 (1 - i_r).

    Parameters
    ----------
    radius_m : array_like
        Tyre radius R0 [m].
    slip_r : array_like
        Resultant slip i_r (fraction).

    Returns
    -------
    numpy.ndarray
        Radius R_i [m].
    """
    return np.asarray(radius_m) * (1.0 - np.asarray(slip_r))


def slip_displacement(
    radius_m: ArrayLike, phi_rad: ArrayLike, slip_r: ArrayLike, contact_length_m: ArrayLike
):
    """Slip displacement of a rim point (P2 Eq 8).

    x = R0 phi (1 - i_r) - H/2; with i_r = 0 it is Eq 9's x0 = R0 phi - H/2.

    Parameters
    ----------
    radius_m : array_like
        Tyre radius R0 [m].
    phi_rad : array_like
        Central angle phi [rad].
    slip_r : array_like
        Resultant slip i_r (fraction).
    contact_length_m : array_like
        Contact length H of the flat [m].

    Returns
    -------
    numpy.ndarray
        Displacement x [m].
    """
    return (
        np.asarray(radius_m) * np.asarray(phi_rad) * (1.0 - np.asarray(slip_r))
        - np.asarray(contact_length_m) / 2
    )


def slip_from_angle(contact_length_m: ArrayLike, radius_m: ArrayLike, phi_rad: ArrayLike) -> np.ndarray:
    """Slip at which Eq 8's displacement is zero (P2 Eq 10).

    i_rd = 1 - H / (2 R0 phi).

    Parameters
    ----------
    contact_length_m : array_like
        Contact length H of the flat [m].
    radius_m : array_like
        Tyre radius R0 [m].
    phi_rad : array_like
        Central angle phi [rad].

    Returns
    -------
    numpy.ndarray
        Kinematic slip i_rd (fraction).
    """
    return 1.0 - np.asarray(contact_length_m) / (2.0 * np.asarray(radius_m) * np.asarray(phi_rad))


def contact_length(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Chord of the flat of a tyre deflected by delta (P2 Eq 11).

    H = 2 sqrt(delta (D - delta)).

    Parameters
    ----------
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Contact length H [m].
    """
    delta = np.asarray(deflection_m, dtype=float)
    return 2.0 * np.sqrt(delta * (np.asarray(diameter_m) - delta))


def deflection_for_length(contact_length_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Deflection that gives a contact length, the inverse of P2 Eq 11.

    delta = (D - sqrt(D^2 - H^2)) / 2, the root with delta <= D/2.

    Parameters
    ----------
    contact_length_m : array_like
        Contact length H [m], at most D.
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Tyre deflection delta [m].

    Raises
    ------
    ParameterError
        If H exceeds D.
    """
    h, d = np.asarray(contact_length_m, dtype=float), np.asarray(diameter_m, dtype=float)
    if np.any(h > d):
        raise ParameterError(f"contact_length_m: must be <= D = {float(np.max(d))} m, got {float(np.max(h))}")
    return h**2 / (2.0 * (d + np.sqrt(d**2 - h**2)))  # = (D - sqrt(D^2 - H^2)) / 2 without cancellation


def rim_abscissa(z_m: ArrayLike, sinkage_m: ArrayLike, deflection_m: ArrayLike, diameter_m: ArrayLike):
    """Abscissa of the rim point at depth z on the arc BC (P2 Eq 15).

    x = sqrt(s (D - s)), s = z0 + delta - z. z = 0 is the entry point at the terrain surface;
    z = z0 gives x = H/2 (the end of the flat).

    Parameters
    ----------
    z_m : array_like
        Depth z of the point on the arc BC [m].
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Abscissa x [m].
    """
    s = np.asarray(sinkage_m) + np.asarray(deflection_m) - np.asarray(z_m)
    return np.sqrt(s * (np.asarray(diameter_m) - s))


def x_half(sinkage_m: ArrayLike, deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Abscissa at the slip sinkage z = z0/2, Eq 15 there (P2 Eq 16).

    x = sqrt((z0/2 + delta)(D - z0/2 - delta)).

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Abscissa x [m].
    """
    return rim_abscissa(np.asarray(sinkage_m) / 2.0, sinkage_m, deflection_m, diameter_m)


def x_full(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Abscissa at the slip sinkage z = z0, Eq 15 there (P2 Eq 17).

    x = sqrt(delta (D - delta)) = H/2.

    Parameters
    ----------
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Abscissa x [m].
    """
    return contact_length(deflection_m, diameter_m) / 2.0


def entry_angle(x_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Entry angle (P2 Eq 12).

    phi_1 = asin(2 x / D).

    Parameters
    ----------
    x_m : array_like
        Abscissa x of the entry point [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Entry angle phi_1 [rad].
    """
    return np.arcsin(2.0 * np.asarray(x_m) / np.asarray(diameter_m))


def exit_angle(contact_length_m: ArrayLike, diameter_m: ArrayLike, mode: str = "geometric") -> np.ndarray:
    """Exit angle phi_2 (P2 Eq 13).

    Parameters
    ----------
    contact_length_m : array_like
        Contact length H of the flat [m].
    diameter_m : array_like
        Tyre diameter D [m].
    mode : {'geometric', 'printed'}, default 'geometric'
        ``"geometric"``: asin(H/D), the angle of the rear end of the flat (sin phi_2 = (H/2)/R0), which
        is what Eq 21 substitutes; ``"printed"``: asin(H/(2D)) as Eqs 13, 14, 18, 19 print it (A11).

    Returns
    -------
    numpy.ndarray
        Exit angle phi_2 [rad].

    Raises
    ------
    ParameterError
        If ``mode`` is not one of the above.
    """
    divisors = {"geometric": 1.0, "printed": 2.0}
    if mode not in divisors:
        raise ParameterError(f"exit_mode: unknown value {mode!r} (expected one of {', '.join(divisors)})")
    return np.arcsin(np.asarray(contact_length_m) / (divisors[mode] * np.asarray(diameter_m)))


def total_angle(entry_rad: ArrayLike, exit_rad: ArrayLike) -> np.ndarray:
    """Total contact angle (P2 Eqs 14, 18, 19).

    phi = phi_1 + phi_2.

    Parameters
    ----------
    entry_rad : array_like
        Entry angle phi_1 [rad].
    exit_rad : array_like
        Exit angle phi_2 [rad].

    Returns
    -------
    numpy.ndarray
        Angle phi [rad].
    """
    return np.asarray(entry_rad) + np.asarray(exit_rad)


def kinematic_slip(
    sinkage_m: ArrayLike,
    deflection_m: ArrayLike,
    diameter_m: ArrayLike,
    branch: str = "eq20",
    exit_mode: str = "geometric",
) -> np.ndarray:
    """Kinematic slip i_rd = 1 - (H/D) / (phi_1 + phi_2) (P2 Eqs 20-21; Eq 10 with Eq 18 or 19).

    Note (A13): with the geometric exit angle Eq 21 is >= 0.5 for every delta, so the paper's
    iteration over i_rd = 10-100 % has no solution below that.

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].
    branch : {'eq20', 'eq21'}, default 'eq20'
        ``"eq20"``: phi_1 from x of Eq 16 (slip sinkage z = z0/2); ``"eq21"``: from Eq 17 (z = z0),
        which makes i_rd independent of z0.
    exit_mode : {'geometric', 'printed'}, default 'geometric'
        Exit angle of Eq 13, see `exit_angle`.

    Returns
    -------
    numpy.ndarray
        Kinematic slip i_rd (fraction).

    Raises
    ------
    ParameterError
        If ``branch`` or ``exit_mode`` is not one of the above.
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
