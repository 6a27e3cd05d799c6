"""What the field run really did at one instant: the plant's truth (never seen by the logger)."""

from __future__ import annotations

from typing import Final

from model.record import Record


class Truth(Record):
    """The plant's state at simulated time ``t_ns`` (SI units).

    Read-only, built at every physics step: a :class:`model.record.Record`.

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

    _fields = (
        "t_ns",
        "position_m",
        "speed_true_mps",
        "wheel_omega_radps",
        "wheel_angle_rad",
        "hub_torque_nm",
        "tractive_force_n",
        "motion_resistance_n",
        "slip",
        "sinkage_m",
        "stuck",
        "obstacle",
    )
    __slots__ = _fields

    def __init__(
        self,
        t_ns: int,
        position_m: float,
        speed_true_mps: float,
        wheel_omega_radps: float,
        wheel_angle_rad: float,
        hub_torque_nm: float,
        tractive_force_n: float,
        motion_resistance_n: float,
        slip: float,
        sinkage_m: float,
        stuck: bool,
        obstacle: bool,
    ) -> None:
        self.t_ns: Final = t_ns
        self.position_m: Final = position_m
        self.speed_true_mps: Final = speed_true_mps
        self.wheel_omega_radps: Final = wheel_omega_radps
        self.wheel_angle_rad: Final = wheel_angle_rad
        self.hub_torque_nm: Final = hub_torque_nm
        self.tractive_force_n: Final = tractive_force_n
        self.motion_resistance_n: Final = motion_resistance_n
        self.slip: Final = slip
        self.sinkage_m: Final = sinkage_m
        self.stuck: Final = stuck
        self.obstacle: Final = obstacle
