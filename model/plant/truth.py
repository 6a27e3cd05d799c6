"""What the field run really did at one instant: the plant's truth (never seen by the logger)."""

from __future__ import annotations

from typing import NamedTuple


class Truth(NamedTuple):
    """The plant's state at simulated time ``t_ns`` (SI units).

    Immutable; a named tuple rather than a frozen dataclass because the plant builds one at every
    physics step and a frozen dataclass's constructor costs several times more.

    Parameters
    ----------
    t_ns : int
        Simulated time [ns].
    position_m : float
        Distance travelled along the path [m].
    speed_true_mps : float
        True ground speed v_a [m/s].
    wheel_omega_radps : float
        Angular speed omega of the instrumented driven wheel [rad/s].
    wheel_angle_rad : float
        Its cumulative rotation angle [rad].
    hub_torque_nm : float
        Torque through the instrumented hub [N m].
    tractive_force_n : float
        Gross tractive force of the vehicle (all driven wheels) [N].
    motion_resistance_n : float
        Total motion resistance [N].
    slip : float
        Slip 1 - v_a / (omega r) [-], NaN when not rolling.
    sinkage_m : float
        Sinkage of the wheel [m].
    stuck : bool
        The vehicle is immobilised.
    obstacle : bool
        A stump or log is under the wheel.
    """

    t_ns: int
    position_m: float
    speed_true_mps: float
    wheel_omega_radps: float
    wheel_angle_rad: float
    hub_torque_nm: float
    tractive_force_n: float
    motion_resistance_n: float
    slip: float
    sinkage_m: float
    stuck: bool
    obstacle: bool
