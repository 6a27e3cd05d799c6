"""Random processes shared by the instruments, drawn from a seeded ``numpy.random.Generator``."""

from __future__ import annotations

import math
from typing import Final

import numpy as np

#: normals drawn per refill of a :class:`NormalStream` (a speed trade-off only; not a model parameter)
_BLOCK: Final = 4096


class NormalStream:
    """Standard normal draws one at a time, from blocks of ``rng.standard_normal`` (same seed, same draws).

    Parameters
    ----------
    rng : numpy.random.Generator
        The seeded source of the blocks.
    """

    __slots__ = ("_block", "_next", "_rng")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._block: list[float] = []
        self._next = 0  # index of the next draw in the block

    def draw(self) -> float:
        """The next standard normal number.

        Returns
        -------
        float
            A draw from N(0, 1).
        """
        if self._next == len(self._block):  # the block is used up: the next one, as Python floats
            self._block = self._rng.standard_normal(_BLOCK).tolist()
            self._next = 0
        value = self._block[self._next]
        self._next += 1
        return value


class OrnsteinUhlenbeck:
    """Zero-mean Ornstein-Uhlenbeck process x(t), stationary std ``sigma``, correlation time ``tau_s``.

    Exact discretisation over a step dt: x <- x a + sigma sqrt(1 - a^2) n, a = exp(-dt / tau),
    n ~ N(0, 1). It starts from a stationary draw.

    Parameters
    ----------
    sigma : float
        Stationary standard deviation sigma, in the unit of x.
    tau_s : float
        Correlation time tau [s].
    normals : NormalStream
        The source of the draws n.

    Attributes
    ----------
    value : float
        The current x.
    """

    __slots__ = ("_a", "_dt_s", "_normals", "_sigma", "_sigma_sqrt_1_a2", "_tau_s", "value")

    def __init__(self, sigma: float, tau_s: float, normals: NormalStream) -> None:
        self._sigma = sigma
        self._tau_s = tau_s
        self._normals = normals
        # the step dt [s] that a and sigma sqrt(1 - a^2) were worked out for (the physics step, fixed)
        self._dt_s = math.nan
        self._a = self._sigma_sqrt_1_a2 = math.nan
        self.value = sigma * normals.draw()

    def step(self, dt_s: float) -> float:
        """Advance by ``dt_s`` [s] and return the new value.

        Parameters
        ----------
        dt_s : float
            Step dt [s].

        Returns
        -------
        float
            The new x, also kept in ``value``.
        """
        if dt_s != self._dt_s:  # a new step: its factors, once
            a = math.exp(-dt_s / self._tau_s)
            self._dt_s, self._a, self._sigma_sqrt_1_a2 = dt_s, a, self._sigma * math.sqrt(1.0 - a * a)
        self.value = self.value * self._a + self._sigma_sqrt_1_a2 * self._normals.draw()
        return self.value
