"""What the field run really did at one instant: the plant's truth (never seen by the logger)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Truth:
    """The plant's state at simulated time ``t_ns`` (SI units).

    :position_m: distance travelled along the path; :speed_true_mps: true ground speed v_a;
    :wheel_omega_radps: angular speed of the instrumented driven wheel; :wheel_angle_rad: its
    cumulative rotation angle; :hub_torque_nm: torque through the instrumented hub;
    :tractive_force_n: gross tractive force of the vehicle (all driven wheels);
    :motion_resistance_n: total motion resistance; :slip: 1 - v_a / (omega r), NaN when not rolling;
    :sinkage_m: sinkage of the wheel; :stuck: the vehicle is immobilised;
    :obstacle: a stump or log is under the wheel.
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
