"""The K3GN-NDC panel meter: DC input -> scaled, averaged display, max/min hold, comparators, status.

Transfer function (instruments.md 1.2, two-point scaling [S]):

.. math::

    D = D_1 + (x - x_1)\\,\\frac{D_2 - D_1}{x_2 - x_1}, \\qquad PV = \\mathrm{round}(D \\cdot 10^{dp})

with :math:`x` the mean of ``averaging_samples`` input samples [A or V] taken every sampling period,
:math:`(x_1, D_1), (x_2, D_2)` the scaling points [input unit, km/h], :math:`dp` the decimal point
and :math:`PV` the present value (display integer, clamped to the display range). The display
refreshes every period x samples. Comparators on PV (display integers), ``hy`` the hysteresis:
H turns on at PV > high and off at PV <= high - hy; L turns on at PV < low and off at
PV >= low + hy; PASS is neither. Faults (:meth:`K3GNMeter.inject`): ``"offline"`` (the meter stops
answering on the bus) and ``"input_open"`` (the input reads 0: an input error on 4-20 mA).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from model.errors import ParameterError
from model.native_math import is_finite
from sensors.faults import switch_fault
from sensors.k3gn.config import K3GNConfig

FAULTS = ("offline", "input_open")


class Comparators(NamedTuple):
    """Comparator outputs H, PASS, L.

    Parameters
    ----------
    h : bool
        Output H: the present value above the band.
    pass_ : bool
        Output PASS: neither H nor L (after the first measurement).
    l : bool
        Output L: the present value below the band.
    """

    h: bool
    pass_: bool
    l: bool


def _round_half_away(value: float) -> int:
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


class K3GNMeter:
    """The emulated K3GN panel meter, driven at the physics rate with :meth:`update`.

    Parameters
    ----------
    config : K3GNConfig
        The meter's configuration.

    Attributes
    ----------
    config : K3GNConfig
        As given.
    held : bool
        Whether measurement is held (setting area 1): nothing is sampled.
    """

    def __init__(self, config: K3GNConfig) -> None:
        self.config = config
        self._period_ns = config.sampling.period_ns
        self._averaging_samples = config.sampling.averaging_samples
        self._faults: set[str] = set()
        self.initialise_settings()
        self.restart()

    # --- settings -------------------------------------------------------------------------------
    def initialise_settings(self) -> None:
        """Settings back to the configuration's values (comparator band, hysteresis, decimal point)."""
        cfg = self.config
        self._decimal_point = cfg.scaling.decimal_point
        self._settings = {
            "comparator_high": self._to_integer(cfg.comparator.high),
            "comparator_low": self._to_integer(cfg.comparator.low),
            "hysteresis": self._to_integer(cfg.comparator.hysteresis),
        }

    def restart(self) -> None:
        """Software reset: no measurement until the next refresh, holds cleared, measuring again."""
        self._next_sample_ns: int | None = None
        self._last_input = 0.0
        self._sum, self._count = 0.0, 0
        self._value: float | None = None
        self._pv = 0
        self._max: int | None = None
        self._min: int | None = None
        self._h = self._l = False
        self._outside_display = False
        self._input_error = False
        self.held = False

    def reset_hold(self) -> None:
        """Reset the maximum and minimum (peak and valley hold) to the present value."""
        self._max = self._min = self._pv if self._value is not None else None

    # --- measurement ----------------------------------------------------------------------------
    def update(self, t_ns: int, input_value: float) -> None:
        """Advance to ``t_ns``; ``input_value`` [A or V] holds from ``t_ns`` until the next call.

        Samples fall every sampling period from the first call; the display changes only when
        ``averaging_samples`` samples are in. While :attr:`held` (setting area 1) nothing is sampled.

        Parameters
        ----------
        t_ns : int
            Time [ns]; not more than a sampling period before the next sample due.
        input_value : float
            The DC input x [A or V], finite.

        Raises
        ------
        model.errors.ParameterError
            For a non-finite ``input_value`` or a ``t_ns`` that goes back in time.
        """
        if not is_finite(input_value):
            raise ParameterError(f"k3gn meter: input_value = {input_value!r} (expected a finite number)")
        if "input_open" in self._faults:
            input_value = 0.0
        period_ns = self._period_ns
        next_ns = t_ns if self._next_sample_ns is None else self._next_sample_ns
        if t_ns < next_ns - period_ns:
            raise ParameterError(f"k3gn meter: t_ns = {t_ns} goes back in time")
        while next_ns <= t_ns:
            sample = input_value if next_ns == t_ns else self._last_input
            if not self.held:
                self._sample(sample)
            next_ns += period_ns
        self._next_sample_ns = next_ns
        self._last_input = input_value

    def _sample(self, x: float) -> None:
        self._sum += x
        self._count += 1
        if self._count == self._averaging_samples:
            self._refresh(self._sum / self._count)
            self._sum, self._count = 0.0, 0

    def _refresh(self, x: float) -> None:
        inp, sc = self.config.input, self.config.scaling
        margin = inp.error_margin * (inp.range_high - inp.range_low)
        self._input_error = not inp.range_low - margin <= x <= inp.range_high + margin
        if self._input_error:
            return
        self._value = sc.display_1 + (x - sc.input_1) * (sc.display_2 - sc.display_1) / (
            sc.input_2 - sc.input_1
        )
        self._render(self._value)
        self._compare()

    def _render(self, value: float) -> None:
        disp = self.config.display
        raw = self._to_integer(value)
        self._outside_display = not disp.minimum <= raw <= disp.maximum
        self._pv = min(max(raw, disp.minimum), disp.maximum)
        self._max = self._pv if self._max is None else max(self._max, self._pv)
        self._min = self._pv if self._min is None else min(self._min, self._pv)

    def _compare(self) -> None:
        pv, s = self._pv, self._settings
        high, low, hyst = s["comparator_high"], s["comparator_low"], s["hysteresis"]
        self._h = pv > high or (self._h and pv > high - hyst)
        self._l = pv < low or (self._l and pv < low + hyst)

    def _to_integer(self, value: float) -> int:
        return _round_half_away(value * 10**self._decimal_point)

    def _to_display(self, integer: int | None) -> float:
        return math.nan if integer is None or self._value is None else integer / 10**self._decimal_point

    # --- faults ---------------------------------------------------------------------------------
    def inject(self, fault: str, active: bool) -> None:
        """Switch a fault on or off: ``"offline"`` or ``"input_open"``.

        Parameters
        ----------
        fault : str
            ``"offline"`` or ``"input_open"``.
        active : bool
            True to switch it on, False to switch it off.

        Raises
        ------
        model.errors.ParameterError
            For any other fault name.
        """
        switch_fault(self._faults, fault, active, FAULTS, "k3gn meter")

    @property
    def online(self) -> bool:
        """False while the meter is off line (it then answers nothing)."""
        return "offline" not in self._faults

    # --- outputs --------------------------------------------------------------------------------
    @property
    def display(self) -> float:
        """The displayed value [km/h]; NaN before the first measurement."""
        return self._to_display(self._pv)

    @property
    def present_value(self) -> int:
        """The display as an integer without the decimal point (0 before the first measurement)."""
        return self._pv

    @property
    def decimal_point(self) -> int:
        """Digits after the decimal point."""
        return self._decimal_point

    @property
    def maximum(self) -> float:
        """Peak hold [km/h]; NaN before the first measurement."""
        return self._to_display(self._max)

    @property
    def minimum(self) -> float:
        """Valley hold [km/h]; NaN before the first measurement."""
        return self._to_display(self._min)

    @property
    def comparators(self) -> Comparators:
        """Comparator outputs; all off before the first measurement."""
        measured = self._value is not None
        return Comparators(h=self._h, pass_=measured and not (self._h or self._l), l=self._l)

    @property
    def status_bits(self) -> int:
        """The status word (C0/0001): error bits and outputs at the configured positions."""
        bits = self.config.status_bits
        comp = self.comparators
        flags = {
            bits.no_measurement: self._value is None,
            bits.outside_display_range: self._outside_display,
            bits.input_error: self._input_error,
            bits.output_h: comp.h,
            bits.output_pass: comp.pass_,
            bits.output_l: comp.l,
        }
        return sum(1 << position for position, on in flags.items() if on)

    @property
    def error_bits(self) -> int:
        """The status bits without the outputs (the 06 01 related information)."""
        bits = self.config.status_bits
        outputs = (1 << bits.output_h) | (1 << bits.output_pass) | (1 << bits.output_l)
        return self.status_bits & ~outputs

    # --- variables on the wire ------------------------------------------------------------------
    def read_variable(self, name: str) -> int:
        """A variable of the map as the integer sent on the wire.

        Parameters
        ----------
        name : str
            The variable's name in the map, such as "present_value".

        Returns
        -------
        int
            Its value (signed; display integers without the decimal point).
        """
        measured = {
            "version": self.config.identity.version,
            "status": self.status_bits,
            "present_value": self._pv,
            "maximum": self._max or 0,
            "minimum": self._min or 0,
            "decimal_point": self._decimal_point,
        }
        return measured[name] if name in measured else self._settings[name]

    def setting_in_range(self, name: str, value: int) -> bool:
        """Whether a setting accepts ``value`` (display integers; decimal point 0..4).

        Parameters
        ----------
        name : str
            The setting's name, such as "comparator_high".
        value : int
            The value (a display integer, or the decimal point).

        Returns
        -------
        bool
            True if ``value`` lies in the setting's range.
        """
        disp = self.config.display
        if name == "decimal_point":
            return 0 <= value <= 4
        return (0 if name == "hysteresis" else disp.minimum) <= value <= disp.maximum

    def write_variable(self, name: str, value: int) -> None:
        """Set a setting from the wire (a decimal-point change restarts the max/min hold).

        Parameters
        ----------
        name : str
            The setting's name.
        value : int
            Its new value (a display integer, or the decimal point).

        Raises
        ------
        ParameterError
            ``value`` is outside the setting's range (see :meth:`setting_in_range`).
        """
        if not self.setting_in_range(name, value):
            raise ParameterError(f"k3gn meter: {name} = {value!r} is out of range")
        if name != "decimal_point":
            self._settings[name] = value
            return
        self._decimal_point = value
        if self._value is not None:
            self._max = self._min = None
            self._render(self._value)
