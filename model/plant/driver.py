"""The driver: holds the target speed from the K3GN display with a human lag, and unsticks the vehicle.

He sees the display ``reaction_time_s`` late and works the throttle with a PI law on the display error
(saturating in [0, 1], integrator held while saturated). He starts in first gear and shifts by the
displayed speed (up-shift and down-shift speeds from the drivetrain) up to the cruise gear. When the
display stays below ``stuck_speed_kmh`` with the throttle down for ``stuck_detect_s``, he backs off
(throttle off for ``back_off_s``), reverses out of the rut for ``reverse_s``, and retries from first
gear. A missing reading (``None``) leaves throttle and gear as they were.
"""

from __future__ import annotations

from collections import deque
from typing import Final

from model.constants import NS_PER_S
from model.plant.config import DriverSpec
from model.plant.drivetrain import REVERSE

#: the driver's routines
DRIVE: Final = "drive"
BACK_OFF: Final = "back_off"
REVERSING: Final = "reversing"


class Driver:
    """Throttle [0, 1] and gear (``driver.gear``, -1 reverse) from what the display shows [km/h].

    Parameters
    ----------
    spec : DriverSpec
        The driver's lag, PI gains and stuck routine.
    target_kmh : float
        Target speed [km/h].
    cruise_gear : int
        The highest gear he uses.
    upshift_kmh : tuple of float
        ``upshift_kmh[g - 1]``: speed to shift from gear g to g + 1 [km/h].
    downshift_kmh : tuple of float
        ``downshift_kmh[g - 1]``: speed below which gear g is left for g - 1 [km/h].
    """

    def __init__(
        self,
        spec: DriverSpec,
        target_kmh: float,
        cruise_gear: int,
        upshift_kmh: tuple[float, ...],
        downshift_kmh: tuple[float, ...],
    ) -> None:
        self.spec = spec
        self.target_kmh = target_kmh
        self.cruise_gear = cruise_gear
        self.upshift_kmh = upshift_kmh
        self.downshift_kmh = downshift_kmh
        self.gear = 1
        self.state = DRIVE
        self.throttle = 0.0
        self.events: list[tuple[int, str, str]] = []
        self._seen: deque[tuple[int, float | None]] = deque()  # (since when, what it shows)
        self._delay_ns = round(spec.reaction_time_s * NS_PER_S)
        self._stuck_detect_ns = spec.stuck_detect_s * NS_PER_S
        self._integral = 0.0
        self._last_ns: int | None = None
        self._state_since_ns = 0
        self._slow_ns = 0

    def _perceived(self, t_ns: int, display_kmh: float | None) -> float | None:
        """What the display showed ``delay`` ago (None before then, or for a missing reading).

        Only the changes of the display are kept: the value at a time is that of the last change
        before it (equal values, -0.0 and 0.0 among them, give the driver equal throttles).
        """
        seen = self._seen
        if not seen or display_kmh != seen[-1][1]:
            seen.append((t_ns, display_kmh))
        reacted_ns = t_ns - self._delay_ns
        while len(seen) > 1 and seen[1][0] <= reacted_ns:
            seen.popleft()
        t_seen, value = seen[0]
        return value if t_seen <= reacted_ns else None

    def _enter(self, state: str, t_ns: int) -> None:
        self.state = state
        self._state_since_ns = t_ns
        self._slow_ns = 0
        self.events.append((t_ns, state, f"gear {self.gear}"))

    def _pi(self, error: float, dt_s: float) -> float:
        s = self.spec
        raw = s.gain_per_kmh * (error + self._integral / s.integral_time_s)
        if 0.0 < raw < 1.0 or (raw >= 1.0 and error < 0.0) or (raw <= 0.0 and error > 0.0):
            self._integral += error * dt_s
        return raw if 0.0 < raw < 1.0 else (1.0 if raw >= 1.0 else 0.0)

    def _shift(self, seen: float) -> None:
        g = self.gear
        if g < self.cruise_gear and seen >= self.upshift_kmh[g - 1]:
            self.gear = g + 1
        elif g > 1 and seen < self.downshift_kmh[g - 1]:
            self.gear = g - 1

    def command(self, t_ns: int, display_kmh: float | None) -> float:
        """Throttle at ``t_ns`` given the display now (the driver reacts to it after his delay).

        Parameters
        ----------
        t_ns : int
            Simulated time [ns].
        display_kmh : float or None
            What the display shows [km/h]; None for a missing reading.

        Returns
        -------
        float
            Throttle in [0, 1].
        """
        s = self.spec
        last_ns = self._last_ns
        dt_ns = 0 if last_ns is None else t_ns - last_ns
        self._last_ns = t_ns
        seen = self._perceived(t_ns, display_kmh)
        state = self.state
        if state == DRIVE:
            if seen is not None:
                slow = abs(seen) < s.stuck_speed_kmh and self.throttle >= s.stuck_throttle
                self._slow_ns = self._slow_ns + dt_ns if slow else 0
                if self._slow_ns >= self._stuck_detect_ns:
                    self.throttle = 0.0
                    self._enter(BACK_OFF, t_ns)
                else:
                    self._shift(seen)
                    self.throttle = self._pi(self.target_kmh - seen, dt_ns / NS_PER_S)
            return self.throttle
        in_state_s = (t_ns - self._state_since_ns) / NS_PER_S
        if state == BACK_OFF:
            self.throttle = 0.0
            if in_state_s >= s.back_off_s:
                self.gear, self.throttle = REVERSE, s.reverse_throttle
                self._enter(REVERSING, t_ns)
        else:  # REVERSING
            self.throttle = s.reverse_throttle
            if in_state_s >= s.reverse_s:
                self.gear, self._integral, self.throttle = 1, 0.0, 0.0
                self._enter(DRIVE, t_ns)
        return self.throttle
