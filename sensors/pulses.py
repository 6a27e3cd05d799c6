"""Pulse-train instruments: edges from a growing phase, and the counter/timer input that times them.

The radar and the wheel pickup both turn a kinematic phase (pulses travelled) into edges: edge ``n``
happens where the phase crosses ``n + offsets[n % len(offsets)]`` (offsets model a tooth-pitch error;
zeros for the radar). The counter/timer input counts the edges, wraps the count like the DBC's
16-bit ``PulseCount``, and reports the rate of the last period and the age of the last edge.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from model.native_math import round_half_even
from model.record import Record
from sensors.noise import NormalStream

#: the DBC's PulseCount wraps at 2^16
COUNT_MODULUS: Final = 1 << 16
#: the DBC's largest LastEdgeAge [s] (16 bits of 10 us)
MAX_EDGE_AGE_S: Final = 0.65535
#: the DBC's largest PulseRate [Hz] (16 bits of 0.1 Hz)
MAX_PULSE_RATE_HZ: Final = 6553.5


#: the smallest positive float: an edge's fraction of its step is never 0
_LEAST_FRACTION: Final = math.nextafter(0.0, 1.0)


class PhaseEdges:
    """Edges of a pulse train whose phase (in pulses) only grows.

    Parameters
    ----------
    offsets : numpy.ndarray
        Threshold offset of each pulse position, in pulses (|offset| < 0.5), cyclic.
    phase : float
        The starting phase [pulses].

    Attributes
    ----------
    phase : float
        The current phase [pulses].
    """

    __slots__ = ("_next", "_offsets", "_period", "_threshold", "phase")

    def __init__(self, offsets: np.ndarray, phase: float) -> None:
        self._offsets = [float(x) for x in offsets]
        self._period = len(self._offsets)
        self.phase = phase
        n = int(np.floor(phase))
        while self._edge_threshold(n) <= phase:
            n += 1
        self._next = n
        self._threshold = self._edge_threshold(n)

    def _edge_threshold(self, n: int) -> float:
        """The phase at which edge ``n`` happens, n + offsets[n % len(offsets)] [pulses]."""
        return n + self._offsets[n % self._period]

    def advance(self, dphase: float) -> list[tuple[int, float]]:
        """Grow the phase by ``dphase >= 0``; the (pulse index, fraction of the step) of each edge crossed.

        Parameters
        ----------
        dphase : float
            Phase growth over the step [pulses], >= 0.

        Returns
        -------
        list of tuple of (int, float)
            In order, the pulse index of each edge crossed and where it lies in the step, a fraction
            in (0, 1]; empty if none.
        """
        start = self.phase
        phase = self.phase = start + dphase
        edges = []
        while (threshold := self._threshold) <= phase:
            # the edge lies after ``start``: a fraction underflowing to 0 (subnormal phases) is the least > 0
            edges.append((self._next, min(max((threshold - start) / dphase, _LEAST_FRACTION), 1.0)))
            self._next += 1
            self._threshold = self._edge_threshold(self._next)
        return edges


class PulseSample(Record):
    """What a counter/timer input reports at one instant (DBC units).

    Read-only, built at every read of the radar and the pickup: a :class:`model.record.Record`.

    Parameters
    ----------
    pulse_count : int
        Cumulative edges modulo 2^16.
    pulse_rate : float
        1 / last period [Hz], 0 without a period.
    last_edge_age : float
        Time since the last edge [s], clipped to 0.65535.
    """

    _fields = ("pulse_count", "pulse_rate", "last_edge_age")
    __slots__ = _fields

    def __init__(self, pulse_count: int, pulse_rate: float, last_edge_age: float) -> None:
        self.pulse_count: Final = pulse_count
        self.pulse_rate: Final = pulse_rate
        self.last_edge_age: Final = last_edge_age


class PulseInput:
    """Counter/timer input fed with edges that carry a Gaussian timing jitter.

    An edge time is clamped to the physics step it fell in and after the previous edge, so time
    order is kept.

    Parameters
    ----------
    jitter_s : float
        RMS timing jitter of an edge [s].
    normals : NormalStream
        Its random source.
    """

    __slots__ = ("_count", "_jitter_ns", "_last_ns", "_normals", "_period_ns")

    def __init__(self, jitter_s: float, normals: NormalStream) -> None:
        self._jitter_ns = jitter_s * 1e9
        self._normals = normals
        self._count = 0
        self._last_ns: int | None = None
        self._period_ns: int | None = None

    def edge(self, t_ns: int, step_start_ns: int, step_end_ns: int) -> None:
        """Record an edge nominally at ``t_ns`` inside the step [step_start_ns, step_end_ns].

        Parameters
        ----------
        t_ns : int
            Nominal edge time [ns].
        step_start_ns : int
            Start of the physics step the edge fell in [ns].
        step_end_ns : int
            End of that step [ns].
        """
        jittered = t_ns + round_half_even(self._jitter_ns * self._normals.draw())
        last_ns = self._last_ns
        earliest = step_start_ns if last_ns is None else max(step_start_ns, last_ns)
        jittered = min(max(jittered, earliest), step_end_ns)
        if last_ns is not None:
            self._period_ns = jittered - last_ns
        self._last_ns = jittered
        self._count += 1

    def sample(self, t_ns: int) -> PulseSample:
        """The count, rate and last-edge age at ``t_ns`` (not before the last edge).

        The rate is 1 / max(last period, age): it falls once the current period outlasts the last
        one, and is 0 when no period is known or the age reaches 0.65535 s.

        Parameters
        ----------
        t_ns : int
            Sample time [ns].

        Returns
        -------
        PulseSample
            Count, rate and last-edge age in DBC units.
        """
        last_ns = self._last_ns
        if last_ns is None:
            return PulseSample(self._count % COUNT_MODULUS, 0.0, MAX_EDGE_AGE_S)
        age_s = max(t_ns - last_ns, 0) * 1e-9
        rate = 0.0
        if self._period_ns is not None and age_s < MAX_EDGE_AGE_S:
            rate = min(1e9 / max(self._period_ns, t_ns - last_ns, 1), MAX_PULSE_RATE_HZ)
        return PulseSample(self._count % COUNT_MODULUS, rate, min(age_s, MAX_EDGE_AGE_S))
