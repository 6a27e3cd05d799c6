"""Engine, manual gearbox and the four driven wheels of the plant (own model, ``plant.toml`` [drivetrain]).

Engine: full-load torque from Table 2's rated power at rated speed (40 kW at 3300 rpm, 115.7 N m) with a
parabolic rise to ``engine_torque_backup`` times that at ``engine_peak_torque_rpm``, a linear governor
droop to zero at high idle; below the peak-torque speed the driver slips the clutch with the engine held
there, so the wheels get the peak torque and the engine's inertia is decoupled (launch, restarts). Table 2's
"maximum net torque 775.74 N m" cannot be an engine torque of a 40 kW, 3300 rpm engine and is not used.
Gearbox: ``gear_ratios`` times ``final_drive`` (Table 2's main drive ratio 1:1 between them). The
driver cruises in the highest gear that turns the engine at least ``cruise_engine_fraction`` of rated
speed at the target speed (with ``planning_slip``), and on the way shifts up once the next gear turns
it at ``upshift_engine_fraction`` (near peak torque), down below ``downshift_engine_fraction``.
"""

from __future__ import annotations

import math
from typing import Final

from model.errors import ParameterError
from model.parameters import Vehicle
from model.plant.config import DrivetrainSpec

RPM: Final = 2.0 * math.pi / 60.0
REVERSE: Final = -1


class Drivetrain:
    """Torque at the driven wheels for a throttle, a gear and a wheel speed.

    Parameters
    ----------
    spec : DrivetrainSpec
        Engine, gearbox and wheel constants (``plant.toml`` [drivetrain]).
    vehicle : Vehicle
        Table 2's vehicle: rated power and speed.
    """

    def __init__(self, spec: DrivetrainSpec, vehicle: Vehicle) -> None:
        self.spec = spec
        self.rated_radps = vehicle.engine_rpm * RPM
        self.rated_torque_nm = vehicle.engine_power_w / self.rated_radps
        self.peak_torque_nm = spec.engine_torque_backup * self.rated_torque_nm
        self.peak_radps = spec.engine_peak_torque_rpm * RPM
        self.idle_radps = spec.engine_idle_rpm * RPM
        self.high_idle_radps = spec.engine_high_idle_rpm * RPM
        self.wheel_inertia_kgm2 = spec.n_driven_wheels * spec.wheel_inertia_kgm2
        # per-step constants: the governor's droop span, the parabola's span and depth
        self._droop_span_radps = self.high_idle_radps - self.rated_radps
        self._rise_span_radps = self.rated_radps - self.peak_radps
        self._rise_depth_nm = self.peak_torque_nm - self.rated_torque_nm
        # by gear: the overall ratio and the inertia with the clutch engaged
        self._ratios = {REVERSE: -spec.reverse_ratio * spec.final_drive}
        for gear, gear_ratio in enumerate(spec.gear_ratios, start=1):
            self._ratios[gear] = gear_ratio * spec.final_drive
        self._engaged_inertia_kgm2 = {
            gear: self.wheel_inertia_kgm2 + spec.engine_inertia_kgm2 * ratio**2
            for gear, ratio in self._ratios.items()
        }

    def full_load_torque(self, engine_radps: float) -> float:
        """Engine full-load torque at an engine speed.

        Below the peak-torque speed the driver slips the clutch with the engine held there, passing the
        peak torque (launch).

        Parameters
        ----------
        engine_radps : float
            Engine speed [rad/s].

        Returns
        -------
        float
            Full-load torque [N m].
        """
        w = abs(engine_radps)
        if self.peak_radps > w:
            w = self.peak_radps
        if w >= self.high_idle_radps:
            return 0.0
        if w >= self.rated_radps:
            return self.rated_torque_nm * (self.high_idle_radps - w) / self._droop_span_radps
        u = (w - self.peak_radps) / self._rise_span_radps
        return self.peak_torque_nm - self._rise_depth_nm * u * u

    def ratio(self, gear: int) -> float:
        """Overall ratio engine/wheel, signed: negative in reverse.

        Parameters
        ----------
        gear : int
            Gear: 1 to the number of gears, or -1 (``REVERSE``).

        Returns
        -------
        float
            Ratio [-].

        Raises
        ------
        ParameterError
            For any other gear.
        """
        try:
            return self._ratios[gear]
        except KeyError:
            raise ParameterError(
                f"drivetrain: gear must be -1 or 1..{len(self.spec.gear_ratios)}, got {gear}"
            ) from None

    def inertia(self, gear: int, wheel_radps: float) -> float:
        """Rotating inertia reduced to the wheels.

        All driven wheels, plus the engine once the clutch is engaged (engine at or above its
        peak-torque speed; a slipping clutch decouples it).

        Parameters
        ----------
        gear : int
            Gear (see `ratio`).
        wheel_radps : float
            Wheel speed [rad/s].

        Returns
        -------
        float
            Inertia [kg m^2].
        """
        if abs(wheel_radps * self.ratio(gear)) < self.peak_radps:
            return self.wheel_inertia_kgm2
        return self._engaged_inertia_kgm2[gear]

    def wheel_torque(self, throttle: float, gear: int, wheel_radps: float) -> float:
        """Total torque at the driven wheels (drag when the throttle is off).

        Parameters
        ----------
        throttle : float
            Throttle in [0, 1].
        gear : int
            Gear (see `ratio`).
        wheel_radps : float
            Wheel speed [rad/s].

        Returns
        -------
        float
            Torque [N m].
        """
        spec = self.spec
        ratio = self.ratio(gear)
        engine = wheel_radps * ratio
        drive = throttle * self.full_load_torque(engine)
        idle = engine / self.idle_radps  # clipped to [-1, 1]
        if not -1.0 < idle < 1.0:
            idle = -1.0 if idle <= -1.0 else 1.0
        drag = (1.0 - throttle) * spec.engine_drag_nm * idle
        return (drive - drag) * ratio * spec.efficiency

    def speed_at(self, gear: int, engine_fraction: float, rolling_radius_m: float) -> float:
        """Ground speed at which ``gear`` turns the engine at ``engine_fraction`` of rated speed.

        With the planning slip.

        Parameters
        ----------
        gear : int
            Gear (see `ratio`).
        engine_fraction : float
            Fraction of rated engine speed [-].
        rolling_radius_m : float
            Rolling radius r [m].

        Returns
        -------
        float
            Ground speed [m/s].
        """
        wheel = engine_fraction * self.rated_radps / self.ratio(gear)
        return wheel * rolling_radius_m * (1.0 - self.spec.planning_slip)

    def gear_for(self, speed_mps: float, rolling_radius_m: float) -> int:
        """The driver's gear for a target speed.

        The highest that turns the engine at least ``cruise_engine_fraction`` of rated speed there.

        Parameters
        ----------
        speed_mps : float
            Target speed [m/s].
        rolling_radius_m : float
            Rolling radius r [m].

        Returns
        -------
        int
            Gear, at least 1.
        """
        fraction = self.spec.cruise_engine_fraction
        for gear in range(len(self.spec.gear_ratios), 0, -1):
            if self.speed_at(gear, fraction, rolling_radius_m) <= speed_mps:
                return gear
        return 1

    def shift_speeds_mps(self, rolling_radius_m: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Up-shift and down-shift speeds.

        Parameters
        ----------
        rolling_radius_m : float
            Rolling radius r [m].

        Returns
        -------
        up : tuple of float
            Speeds [m/s] to shift from gear g to g+1 once g+1 turns the engine at
            ``upshift_engine_fraction``, indexed by g - 1.
        down : tuple of float
            Speeds [m/s] to shift from gear g to g-1 once g turns it below ``downshift_engine_fraction``,
            indexed by g - 1.
        """
        n = len(self.spec.gear_ratios)
        up = tuple(
            self.speed_at(g + 1, self.spec.upshift_engine_fraction, rolling_radius_m) for g in range(1, n)
        )
        down = tuple(
            self.speed_at(g, self.spec.downshift_engine_fraction, rolling_radius_m) for g in range(1, n + 1)
        )
        return up, down
