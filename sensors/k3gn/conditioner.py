"""F/V signal conditioner ahead of the K3GN: pulse frequency [Hz] -> 4-20 mA (or 0-10 V).

Static characteristic (linear, saturating) followed by a first-order lag:

.. math::

    u = y_0 + (y_1 - y_0)\\,\\min(f / f_{fs},\\; s), \\qquad \\tau\\,\\dot y = u - y

with :math:`f` the input frequency [Hz], :math:`f_{fs}` the full-scale frequency [Hz],
:math:`y_0, y_1` the outputs at 0 Hz and at full scale [A or V], :math:`s` the saturation
(fraction of the span) and :math:`\\tau` the time constant [s]. The lag is integrated exactly for a
frequency held constant over each step (zero-order hold). Parameters: ``[conditioner]`` in
``k3gn.toml`` [M].
"""

from __future__ import annotations

import math

from model.errors import ParameterError
from sensors.k3gn.config import ConditionerConfig


class FrequencyConditioner:
    """Frequency-to-analog converter with span, saturation and first-order lag.

    Parameters
    ----------
    config : ConditionerConfig
        Outputs, full scale, lag and saturation (``[conditioner]``).

    Attributes
    ----------
    config : ConditionerConfig
        As given.
    """

    def __init__(self, config: ConditionerConfig) -> None:
        self.config = config
        # the constants of the step, read once (the config's class is not compiled)
        self._output_low = config.output_low
        self._full_scale_hz = config.full_scale_hz
        self._saturation = config.saturation
        self._time_constant_s = config.time_constant_s
        self._span = config.output_high - config.output_low  # y_1 - y_0
        # the step dt [s] of the latest update and the lag's share of the step, -expm1(-dt / tau)
        self._dt_s = math.nan
        self._lag_share = math.nan
        self._output = config.output_low
        self._last_t_ns: int | None = None
        self._target = config.output_low

    def static_output(self, frequency_hz: float) -> float:
        """The settled output for a constant ``frequency_hz`` [A or V].

        Parameters
        ----------
        frequency_hz : float
            Input frequency f [Hz], >= 0.

        Returns
        -------
        float
            u = y_0 + (y_1 - y_0) min(f / f_fs, s) [A or V].

        Raises
        ------
        model.errors.ParameterError
            If ``frequency_hz`` is negative or NaN.
        """
        if not frequency_hz >= 0.0:
            raise ParameterError(f"conditioner: frequency_hz = {frequency_hz!r} (expected >= 0)")
        fraction = min(frequency_hz / self._full_scale_hz, self._saturation)
        return self._output_low + self._span * fraction

    def update(self, t_ns: int, frequency_hz: float) -> None:
        """Advance to ``t_ns`` with the frequency held since the previous call, then hold ``frequency_hz``.

        The first call starts the output settled at ``frequency_hz``.

        Parameters
        ----------
        t_ns : int
            Time [ns], not before the previous call.
        frequency_hz : float
            Input frequency f held from ``t_ns`` on [Hz], >= 0.

        Raises
        ------
        model.errors.ParameterError
            If ``t_ns`` is before the previous call, or ``frequency_hz`` is negative or NaN.
        """
        last_t_ns = self._last_t_ns
        dt_s = 0.0
        if last_t_ns is not None:
            dt_s = (t_ns - last_t_ns) * 1e-9
            if dt_s < 0:
                raise ParameterError(f"conditioner: t_ns = {t_ns} is before the previous {last_t_ns}")
        target = self.static_output(frequency_hz)
        tau = self._time_constant_s
        if last_t_ns is None or tau == 0.0:  # settled at once
            self._output = target
        else:  # first-order lag towards the frequency held since the previous call
            if dt_s != self._dt_s:
                self._dt_s, self._lag_share = dt_s, -math.expm1(-dt_s / tau)
            self._output += (self._target - self._output) * self._lag_share
        self._last_t_ns = t_ns
        self._target = target

    @property
    def output(self) -> float:
        """The present output [A or V]."""
        return self._output
