"""Random processes shared by the instruments, drawn from a seeded ``numpy.random.Generator``."""

from __future__ import annotations

import math

import numpy as np

#: normals drawn per refill of a :class:`NormalStream` (a speed trade-off only; not a model parameter)
_BLOCK = 4096


class NormalStream:
    """Standard normal draws one at a time, from blocks of ``rng.standard_normal`` (same seed, same draws).

    Parameters
    ----------
    rng : numpy.random.Generator
        The seeded source of the blocks.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._block = np.empty(0)
        self._next = 0

    def draw(self) -> float:
        """The next standard normal number.

        Returns
        -------
        float
            A draw from N(0, 1).
        """
        if self._next == self._block.size:
            self._block = self._rng.standard_normal(_BLOCK)
            self._next = 0
        value = float(self._block[self._next])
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

    def __init__(self, sigma: float, tau_s: float, normals: NormalStream) -> None:
        self._sigma = sigma
        self._tau_s = tau_s
        self._normals = normals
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
        a = math.exp(-dt_s / self._tau_s)
        self.value = self.value * a + self._sigma * math.sqrt(1.0 - a * a) * self._normals.draw()
        return self.value
