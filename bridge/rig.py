"""The emulated rig: the field run (plant), its instruments, the K3GN and its gateway, onto a bus.

At every physics step the driver reads the K3GN display and sets the throttle, the plant advances,
every instrument sees the new truth, and the messages whose DBC cycle time has come are read from
their instruments and published. The K3GN is served through the real CompoWay/F (or Modbus) bytes:
in-process over a loopback port by default, or over a real serial port. Faults listed by the
scenario are switched on and off at their times. Same scenario and seed: the same frames, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from bridge.errors import BusError
from bridge.k3gn_gateway import K3GNGateway
from bridge.publisher import Publisher, Schedule
from model.errors import ParameterError
from model.native_math import is_finite
from model.plant import FieldRun
from model.plant.truth import Truth
from model.scenario import Scenario
from sensors.k3gn import FrequencyConditioner, K3GNMeter, K3GNServices, LoopbackPort, load_config, make_server
from sensors.k3gn.loopback import FAULTS as PORT_FAULTS
from sensors.k3gn.meter import FAULTS as METER_FAULTS
from sensors.pickup import WheelPickup, WheelPickupParams
from sensors.radar import DopplerRadar, RadarParams
from sensors.torque import TorqueTransducer, TorqueTransducerParams

#: seed streams, one per instrument (numpy SeedSequence spawn order; never reorder)
_STREAMS = ("torque", "radar", "pickup", "k3gn", "can")
_CAN_FAULTS = ("error_frames", "bus_off")
#: messages of the K3GN gateway (left to ``lgp30 gateway`` when the meter is served on a serial port)
GATEWAY_MESSAGES = ("K3GNDisplay", "K3GNGatewayStats")
_FORCE, _SLIP, _STEPS = range(3)  # columns of a TruthWindows sum


class TruthWindows:
    """Truth averaged per logger window (for the run summary's ``truth``; never sent on the bus).

    The steps come in time order: the window being summed is kept in plain attributes, and goes into
    :attr:`sums` when a step falls into the next one (no look-up per step).

    Parameters
    ----------
    period_ns : int
        The logger window [ns].
    epoch_ns : int
        Wall-clock time [ns since 1970] of simulated t = 0.

    Attributes
    ----------
    sums : dict of int to tuple of float
        Per window end [ns since 1970]: sums of tractive force [N] and slip, and the step count
        (a float, exact to 2**53); the window being summed is not in it yet (:meth:`all_sums`).
    """

    def __init__(self, period_ns: int, epoch_ns: int) -> None:
        self.period_ns = period_ns
        self.epoch_ns = epoch_ns
        self.sums: dict[int, tuple[float, float, float]] = {}
        self._end = -1  # end of the window being summed [ns since 1970]; -1 before the first step
        self._force = self._slip = self._steps = 0.0

    def add(self, truth: Truth) -> None:
        """Fold one physics step into the window it ends in (a Rig ``on_truth`` callback).

        Parameters
        ----------
        truth : model.plant.truth.Truth
            The plant's state after the step, later than the one before (a non-finite slip counts as 0).
        """
        end = ((self.epoch_ns + truth.t_ns) // self.period_ns + 1) * self.period_ns
        if end != self._end:
            self._close_window()
            self._end = end
        self._force += truth.tractive_force_n
        slip = truth.slip
        self._slip += slip if is_finite(slip) else 0.0
        self._steps += 1.0

    def _close_window(self) -> None:
        """The window being summed into :attr:`sums` (none before the first step)."""
        if self._end >= 0:
            self.sums[self._end] = (self._force, self._slip, self._steps)
        self._force = self._slip = self._steps = 0.0

    def all_sums(self) -> dict[int, tuple[float, float, float]]:
        """:attr:`sums` and the window being summed.

        Returns
        -------
        dict of int to tuple of float
            Per window end, as :attr:`sums`.
        """
        if self._end < 0:
            return dict(self.sums)
        return {**self.sums, self._end: (self._force, self._slip, self._steps)}

    def mean_force_n(self, window_ends: Sequence[int], gate: int) -> float:
        """Mean truth tractive force [N] over the gates ending at ``window_ends``.

        Parameters
        ----------
        window_ends : sequence of int
            End times of the gates [ns since 1970], logger window ends.
        gate : int
            Logger windows per gate, the last ending at each of ``window_ends``.

        Returns
        -------
        float
            The mean of the gates' means [N]; NaN without gates.
        """
        return self._mean(window_ends, gate, _FORCE)

    def mean_slip(self, window_ends: Sequence[int], gate: int) -> float:
        """Mean truth slip [-] over the gates ending at ``window_ends``.

        Parameters
        ----------
        window_ends : sequence of int
            End times of the gates [ns since 1970], logger window ends.
        gate : int
            Logger windows per gate, the last ending at each of ``window_ends``.

        Returns
        -------
        float
            The mean of the gates' means [-]; NaN without gates.
        """
        return self._mean(window_ends, gate, _SLIP)

    def _mean(self, window_ends: Sequence[int], gate: int, column: int) -> float:
        if not window_ends:
            return float("nan")
        sums = self.all_sums()
        means = []
        for end in window_ends:
            rows = [row for j in range(gate) if (row := sums.get(end - j * self.period_ns))]
            means.append(sum((r[column] for r in rows), 0.0) / sum((r[_STEPS] for r in rows), 0.0))
        return float(np.mean(means))


class Rig:
    """Plant + instruments + K3GN + gateway, publishing with ``publisher``.

    The meter is polled in-process through a :class:`LoopbackPort` with the real protocol bytes;
    with ``serve_gateway=False`` the rig leaves the gateway's messages to a gateway in another
    process (the meter is then served on a serial port by the caller, see ``lgp30 emulate --k3gn-pty``).

    Parameters
    ----------
    scenario : model.scenario.Scenario
        The run: plant, driver, faults and seed.
    publisher : Publisher
        Sends the frames.
    protocol : str
        The K3GN's protocol, 'compoway' or 'modbus'.
    on_truth : callable or None
        Called with the truth of every physics step; None for nothing.
    serve_gateway : bool
        Whether the rig publishes the gateway's messages (K3GNDisplay, K3GNGatewayStats).

    Attributes
    ----------
    run : model.plant.FieldRun
        The plant and its driver.
    torque : TorqueTransducer
        The hub torque transducer.
    radar : DopplerRadar
        The Doppler radar.
    pickup : WheelPickup
        The wheel pickup.
    meter : K3GNMeter
        The K3GN panel meter.
    conditioner : FrequencyConditioner
        The F/V conditioner from the radar to the meter.
    k3gn_server : ProtocolServer
        The meter's protocol server.
    k3gn_port : LoopbackPort
        The in-process port to it.
    gateway : K3GNGateway
        The gateway polling it.
    schedule : Schedule
        The messages sent and their cycles.
    t_ns : int
        Simulated time of the latest step [ns].

    Raises
    ------
    model.errors.ParameterError
        For a fault of the scenario with an unknown target or name.
    """

    def __init__(
        self,
        scenario: Scenario,
        publisher: Publisher,
        *,
        protocol: str = "compoway",
        on_truth: Callable[[Truth], None] | None = None,
        serve_gateway: bool = True,
    ) -> None:
        self.scenario = scenario
        self.publisher = publisher
        self.run = FieldRun(scenario)
        seeds = np.random.SeedSequence(scenario.seed).spawn(len(_STREAMS))
        rngs = {name: np.random.default_rng(s) for name, s in zip(_STREAMS, seeds, strict=True)}
        self.torque = TorqueTransducer(TorqueTransducerParams.from_config(), rngs["torque"])
        self.radar = DopplerRadar(RadarParams.from_config(), rngs["radar"])
        self.pickup = WheelPickup(WheelPickupParams.from_config(), rngs["pickup"])
        config = load_config()
        self.meter = K3GNMeter(config)
        self.conditioner = FrequencyConditioner(config.conditioner)
        self.k3gn_server = make_server(K3GNServices(self.meter), protocol, config.comms.unit)
        self.k3gn_port = LoopbackPort(self.k3gn_server, rng=rngs["k3gn"])
        self.gateway = K3GNGateway(self.k3gn_port, protocol=protocol, unit=config.comms.unit, config=config)
        schedule = Schedule.from_database(self.run.dt_ns)
        if not serve_gateway:
            cycles = {k: v for k, v in schedule.cycle_ns.items() if k not in GATEWAY_MESSAGES}
            schedule = Schedule(cycles, schedule.step_ns)
        self.schedule = schedule
        self._reader_of = self._readers()
        self.on_truth = on_truth
        self._instruments: dict[str, TorqueTransducer | DopplerRadar | WheelPickup] = {
            "torque": self.torque,
            "radar": self.radar,
            "pickup": self.pickup,
        }
        self._faults = self._fault_timeline()
        self._next_fault_ns = self._faults[0][0] if self._faults else math.inf
        # the CAN faults (_CAN_FAULTS) on or off, as flags: tested at every step
        self._bus_off = self._error_frames = False
        self.t_ns = 0

    def _fault_timeline(self) -> list[tuple[int, str, str, bool]]:
        events = []
        for spec in self.scenario.faults:
            if spec.target == "can":
                if spec.fault not in _CAN_FAULTS:
                    raise ParameterError(
                        f"fault: unknown CAN fault {spec.fault!r} (known: {', '.join(_CAN_FAULTS)})"
                    )
            elif spec.target == "k3gn":
                if spec.fault not in PORT_FAULTS + METER_FAULTS:
                    known = ", ".join(PORT_FAULTS + METER_FAULTS)
                    raise ParameterError(f"fault: unknown K3GN fault {spec.fault!r} (known: {known})")
            elif spec.target in self._instruments:
                self._instruments[spec.target].inject(spec.fault, False)  # validates the name
            else:
                raise ParameterError(f"fault: unknown target {spec.target!r}")
            events.append((round(spec.start_s * 1e9), spec.target, spec.fault, True))
            events.append((round(spec.end_s * 1e9), spec.target, spec.fault, False))
        return sorted(events)

    def _apply_faults(self, t_ns: int) -> None:
        while self._faults and self._faults[0][0] <= t_ns:
            _, target, fault, active = self._faults.pop(0)
            if target == "can":
                if fault == "bus_off":
                    self._bus_off = active
                else:  # "error_frames"
                    self._error_frames = active
            elif target == "k3gn":
                (self.meter if fault in METER_FAULTS else self.k3gn_port).inject(fault, active)
            else:
                self._instruments[target].inject(fault, active)
        self._next_fault_ns = self._faults[0][0] if self._faults else math.inf

    @property
    def done(self) -> bool:
        """Whether the plant's run is over."""
        return self.run.done

    def step(self) -> Truth:
        """One physics step: driver, plant, instruments, and the frames that are due.

        Returns
        -------
        model.plant.truth.Truth
            The plant's state after the step.
        """
        meter, t = self.meter, self.t_ns
        display = meter.display
        throttle = self.run.driver.command(t, display if meter.online and is_finite(display) else None)
        truth = self.run.step(throttle)
        t = self.t_ns = truth.t_ns
        if t >= self._next_fault_ns:
            self._apply_faults(t)
        self.torque.update(t, truth)
        self.radar.update(t, truth)
        self.pickup.update(t, truth)
        self.conditioner.update(t, self.radar.frequency_hz)
        meter.update(t, self.conditioner.output)
        if self.on_truth is not None:
            self.on_truth(truth)
        names = self.schedule.due(t)
        if names:
            self._publish(names, t)
        return truth

    def _readers(self) -> dict[str, Callable[[int], object]]:
        """The reading of each message of the schedule at ``t_ns``, by message name."""
        readers: dict[str, Callable[[int], object]] = {
            "TorqueBridge": self.torque.read,
            "TorqueAmpConfig": self.torque.read_config,
            "RadarSpeed": self.radar.read,
            "WheelPickup": self.pickup.read,
            "K3GNDisplay": lambda t_ns: self.gateway.poll(),
            "K3GNGatewayStats": lambda t_ns: self.gateway.stats,
        }
        for name in self.schedule.cycle_ns:
            if name not in readers:  # pragma: no cover - the DBC and this table are kept in step by tests
                raise BusError(f"rig: no instrument sends {name}")
        return readers

    def _publish(self, names: tuple[str, ...], t_ns: int) -> None:
        if self._bus_off:
            return
        publisher, readers = self.publisher, self._reader_of
        for name in names:
            publisher.send_reading(name, readers[name](t_ns), t_ns)
            if self._error_frames and name == "RadarSpeed":
                publisher.send_error_frame(t_ns)

    def step_until_sent(self, frames: int) -> None:
        """Step until ``frames`` more frames (data and error frames) have been sent, or the run is over.

        One call for a batch of frames, so that a caller's loop does not run at every step.

        Parameters
        ----------
        frames : int
            Frames to send; none is stepped for ``frames <= 0``.
        """
        publisher, run = self.publisher, self.run
        target = publisher.frames_sent + publisher.error_frames_sent + frames
        while not run.done and publisher.frames_sent + publisher.error_frames_sent < target:
            self.step()

    def run_to_end(self, max_steps: int | None = None) -> int:
        """Step until the plant is done; returns the number of steps.

        Parameters
        ----------
        max_steps : int or None
            Stop after this many steps at the latest; None for no limit.

        Returns
        -------
        int
            The number of steps taken.
        """
        steps = 0
        while not self.run.done and (max_steps is None or steps < max_steps):
            self.step()
            steps += 1
        return steps
