"""The field run: longitudinal dynamics and wheel spin of the LGP-30 at the physics rate, integer-ns time.

One equivalent driven axle carries the vehicle (the four driven wheels lumped, ``n_driven_wheels``);
obstacles act on the front axle at ``x`` and on the rear axle a wheel base behind. Each step
(explicit Euler, ``dt`` = 1/physics rate):

- engine torque through the driver's gear to the wheels; rotating inertia reduced to the wheels;
- regularised slip ``s = (omega r - v) / max(|omega r|, |v|, v_eps)`` and the soil's traction;
- sinkage relaxes to its target (static x creep x slip-sinkage) at ``1/tau = 1/T + |v|/L``;
- resistance ``W (rho_tyre + sqrt(dz/(D - dz)) + obstacles)`` with dz the sinkage beyond the rut
  already in the cell; Karnopp stiction: a vehicle at rest stays at rest while the traction does not
  exceed the resistance (the reported resistance is then the reaction that holds it);
- a wheel spinning at rest digs the rut ahead of it (each retry meets a longer rut);
- stuck: below ``[stuck] speed_mps`` with throttle for ``time_s``; free again above
  ``release_speed_mps`` ahead of where it stuck.
"""

from __future__ import annotations

import math
from typing import Final

from model.constants import NS_PER_S
from model.parameters import G_N_PER_KG, Vehicle, tyre, vehicle
from model.plant import soil
from model.plant.config import PlantSpec, plant_spec
from model.plant.driver import Driver
from model.plant.drivetrain import REVERSE, Drivetrain
from model.plant.terrain_field import TerrainField
from model.plant.truth import Truth
from model.scenario import Scenario
from model.terrain import TerrainProfile
from model.tyre import TyreContact, tyre_contact, tyre_pressure

SLIP_SPEED_FLOOR_MPS: Final = 0.2  # v_eps of the regularised slip (keeps the explicit step stable)
REST_SPEED_MPS: Final = 2e-3  # below this a vehicle whose traction cannot beat the resistance is at rest
ROLLING_SPEED_MPS: Final = 1e-3  # Truth.slip is NaN when omega r is below this
DIGGING_SLIP: Final = 0.5  # a wheel at rest with more slip than this digs its rut (see _dig)


class FieldRun:
    """One field run of ``scenario``: ``step(throttle)`` advances one physics step and returns Truth.

    Parameters
    ----------
    scenario : Scenario
        The run.
    spec : PlantSpec, optional
        The plant's constants; default ``plant.toml``.
    vehicle_params : Vehicle, optional
        The vehicle; default Table 2's.
    """

    def __init__(
        self, scenario: Scenario, spec: PlantSpec | None = None, vehicle_params: Vehicle | None = None
    ):
        self.scenario = scenario
        self.spec = spec = plant_spec() if spec is None else spec
        self.vehicle = vehicle() if vehicle_params is None else vehicle_params
        self.tyre = tyre()
        n = spec.drivetrain.n_driven_wheels
        self.load_per_tyre_n = scenario.load_n / n
        self.contact: TyreContact = tyre_contact(
            scenario.inflation_reduction, self.load_per_tyre_n, self.tyre
        )
        contact_area_m2 = self.contact.width_m * self.contact.contact_length_m
        self.pressure_pa = float(self.load_per_tyre_n / contact_area_m2)
        self.peak_pressure_pa = soil.peak_pressure(
            self.pressure_pa, float(tyre_pressure(scenario.inflation_reduction)), spec.soil
        )
        self.mass_kg = scenario.load_n / G_N_PER_KG
        self.dt_ns = scenario.dt_ns
        self.drivetrain = Drivetrain(spec.drivetrain, self.vehicle)
        radius = float(self.contact.rolling_radius_m)
        up, down = self.drivetrain.shift_speeds_mps(radius)
        self.driver = Driver(
            spec.driver,
            scenario.target_speed_kmh,
            self.drivetrain.gear_for(scenario.target_speed_mps, radius),
            tuple(3.6 * u for u in up),
            tuple(3.6 * d for d in down),
        )
        profile = TerrainProfile.draw(scenario.terrain, scenario.seed, length_m=scenario.distance_m)
        self.terrain = TerrainField(
            profile,
            scenario.distance_m,
            self.pressure_pa,
            self.peak_pressure_pa,
            self.tyre.diameter_m,
            spec,
            scenario.seed,
        )
        self.papers_traction = (
            soil.PapersModelTraction(
                soil.papers_model_soil(scenario.terrain, dict(scenario.papers_model_soil)),
                scenario.load_n,
                self.contact,
            )
            if scenario.plant == "papers-model"
            else None
        )
        # constants of the physics step
        self._dt_s = self.dt_ns / NS_PER_S
        self._distance_m = scenario.distance_m
        self._max_duration_ns = scenario.max_duration_ns
        self._n_driven_wheels = n
        self._radius_m = float(self.contact.rolling_radius_m)
        self._width_m = float(self.contact.width_m)
        self._contact_length_m = float(self.contact.contact_length_m)
        self._half_contact_m = 0.5 * self._contact_length_m
        self._load_n = scenario.load_n
        self._tyre_diameter_m = self.tyre.diameter_m
        self._wheel_base_m = self.vehicle.wheel_base_m
        self._hysteresis_rho = (
            spec.soil.tyre_hysteresis * float(self.contact.deflection_m) / self.tyre.section_height_m
        )
        self._sinkage_rest_rate = 1.0 / spec.soil.sinkage_time_s  # 1/T of the sinkage relaxation
        self._stuck_ns = spec.stuck.time_s * NS_PER_S
        self.t_ns = 0
        self.position_m = 0.0
        self.speed_mps = 0.0
        self.omega_radps = 0.0
        self.angle_rad = 0.0
        self.sinkage_m = self.terrain.z_static[self.terrain.index(0.0)]
        self.stuck = False
        self.stuck_time_ns = 0
        self._slip = 0.0
        self._slow_ns = 0
        self._stuck_at = (0, 0.0)
        self._cell = self.terrain.index(0.0)
        self._obstacle = -1
        self._events: list[tuple[int, str, str]] = []

    @property
    def done(self) -> bool:
        """The path end is reached or the safety limit on simulated time is hit."""
        return self.position_m >= self._distance_m or self.t_ns >= self._max_duration_ns

    @property
    def events(self) -> list[tuple[int, str, str]]:
        """``(t_ns, kind, detail)``: 'stuck', 'unstuck', 'obstacle' and the driver's states, in time order."""
        return sorted(self._events + self.driver.events, key=lambda e: e[0])

    def _resistance_coefficient(self, cell: int, direction: float) -> tuple[float, int]:
        """Resistance per unit weight [-] moving in ``direction`` (sign), and the obstacle under the
        front wheel (-1: none). The rut resistance counts the sinkage beyond the rut already left in
        the cell ahead of the wheel in that direction."""
        terrain = self.terrain
        position = self.position_m
        ahead = terrain.index(position + math.copysign(self._half_contact_m, direction))
        new_sinkage = self.sinkage_m - terrain.rut[ahead]
        if not new_sinkage > 0.0:
            new_sinkage = 0.0
        rho = self._hysteresis_rho + soil.rut_resistance_coefficient(new_sinkage, self._tyre_diameter_m)
        obstacle_id = terrain.obstacle_id
        front = obstacle_id[cell]
        rear = obstacle_id[terrain.index(position - self._wheel_base_m)]
        for ob in (front, rear):
            if ob >= 0:
                rho += 0.5 * terrain.obstacles[ob].resistance
        return rho, front

    def step(self, throttle: float) -> Truth:
        """Advance one physics step with the driver's throttle (gear from ``self.driver``).

        Parameters
        ----------
        throttle : float
            Throttle in [0, 1] (clipped).

        Returns
        -------
        Truth
            The plant's state after the step.
        """
        soil_spec, terrain, drivetrain = self.spec.soil, self.terrain, self.drivetrain
        dt = self._dt_s
        throttle = float(throttle)
        if not 0.0 < throttle < 1.0:
            throttle = 1.0 if throttle >= 1.0 else 0.0
        gear = self.driver.gear
        radius = self._radius_m
        weight = self._load_n
        n = self._n_driven_wheels
        v, omega = self.speed_mps, self.omega_radps
        abs_v = abs(v)
        cell = self._cell
        rut = terrain.rut

        target = soil.sinkage_target(terrain.z_static[cell], v, self._slip, soil_spec)
        rate = self._sinkage_rest_rate + abs_v / soil_spec.sinkage_relax_length_m
        relaxed = rate * dt
        sinkage = self.sinkage_m = self.sinkage_m + (target - self.sinkage_m) * (
            relaxed if relaxed < 1.0 else 1.0
        )
        rut_depth = rut[cell]
        depth = rut_depth if rut_depth > sinkage else sinkage

        contact_length = self._contact_length_m + math.sqrt(self._tyre_diameter_m * depth)
        capacity = weight * terrain.mu[cell] + (n * terrain.cohesion[cell] * self._width_m * contact_length)
        slip_constant = soil_spec.slip_modulus_factor * terrain.k_w[cell] / contact_length
        rim = omega * radius
        slip_speed = abs(rim)
        if abs_v > slip_speed:
            slip_speed = abs_v
        if slip_speed < SLIP_SPEED_FLOOR_MPS:
            slip_speed = SLIP_SPEED_FLOOR_MPS
        slip = self._slip = (rim - v) / slip_speed
        if self.papers_traction is None:
            traction = soil.traction(slip, capacity, slip_constant)
        else:
            traction = self.papers_traction(slip)
        direction = v if abs_v >= REST_SPEED_MPS else traction
        rho, obstacle = self._resistance_coefficient(cell, direction)
        resistance_max = rho * weight

        if abs_v < REST_SPEED_MPS and abs(traction) <= resistance_max:
            resistance, v_new = traction, 0.0
        else:
            mass = self.mass_kg
            resistance = math.copysign(resistance_max, direction)
            v_new = v + (traction - resistance) / mass * dt
            if v != 0.0 and v_new * v < 0.0:  # resistance stops the vehicle, it cannot reverse it
                v_new = 0.0
                resistance = traction + mass * v / dt

        inertia = drivetrain.inertia(gear, omega)
        alpha = (drivetrain.wheel_torque(throttle, gear, omega) - radius * traction) / inertia
        hub_torque = (radius * traction + drivetrain.wheel_inertia_kgm2 * alpha) / n

        t_ns = self.t_ns = self.t_ns + self.dt_ns
        omega = self.omega_radps = omega + alpha * dt
        self.speed_mps = v_new
        position = self.position_m = self.position_m + v_new * dt
        angle = self.angle_rad = self.angle_rad + omega * dt
        new_cell = self._cell = terrain.index(position)
        if new_cell != cell:  # the rut left behind keeps the deepest sinkage
            rut[cell] = max(rut[cell], sinkage)
        if v_new == 0.0 and abs(slip) > DIGGING_SLIP:
            self._dig(cell, contact_length, depth, dt)
        self._update_stuck(throttle, gear)
        if obstacle != self._obstacle:
            self._note_obstacle(obstacle)
        rim = omega * radius
        return Truth(  # positional, in the order of Truth's fields (cheaper than keywords)
            t_ns,
            position,
            v_new,
            omega,
            angle,
            hub_torque,
            traction,
            resistance,
            1.0 - v_new / rim if abs(rim) >= ROLLING_SPEED_MPS else math.nan,
            depth,
            self.stuck,
            obstacle >= 0,
        )

    def _dig(self, cell: int, contact_length: float, depth: float, dt: float) -> None:
        """A wheel spinning at rest digs: the rut under and ahead of it deepens towards its sinkage
        with time constant ``dig_time_s`` (the next attempt meets a partly formed rut)."""
        rut = self.terrain.rut
        gain = min(1.0, dt / self.spec.soil.dig_time_s)
        for i in range(cell, self.terrain.index(self.position_m + contact_length) + 1):
            rut[i] += (depth - rut[i]) * gain if depth > rut[i] else 0.0

    def _update_stuck(self, throttle: float, gear: int) -> None:
        s = self.spec.stuck
        if self.stuck:
            self.stuck_time_ns += self.dt_ns
            if self.speed_mps > s.release_speed_mps and self.position_m > self._stuck_at[1]:
                self.stuck = False
                self._events.append(
                    (self.t_ns, "unstuck", f"after {(self.t_ns - self._stuck_at[0]) / NS_PER_S:.1f} s")
                )
            return
        slow = abs(self.speed_mps) < s.speed_mps and throttle >= s.throttle and gear != REVERSE
        self._slow_ns = self._slow_ns + self.dt_ns if slow else 0
        if self._slow_ns >= self._stuck_ns:
            self.stuck = True
            self._stuck_at = (self.t_ns, self.position_m)
            self._events.append((self.t_ns, "stuck", f"at {self.position_m:.1f} m"))

    def _note_obstacle(self, obstacle: int) -> None:
        """The obstacle under the front wheel changed to ``obstacle`` (-1: none)."""
        if obstacle >= 0:
            ob = self.terrain.obstacles[obstacle]
            self._events.append(
                (self.t_ns, "obstacle", f"{ob.kind} {ob.height_m * 100:.0f} cm at {ob.start_m:.1f} m")
            )
        self._obstacle = obstacle
