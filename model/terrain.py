"""The 200 m terrain profile: 15 survey stations drawn from Table 1, interpolated between them.

Distribution (A30: the papers state neither distribution nor correlation): each property is drawn
independently at each station. The default ``"lognormal"`` is the moment-matched log-normal
(same mean and SD as Table 1; always positive, the usual model for stiffness and density); the option
``"truncnormal"`` is a normal truncated below at 5 % of the mean (model-notes' reading). The friction
angle is normal in both, clipped to [1 deg, 60 deg]. Between stations properties are interpolated
linearly; beyond the ends they are held constant.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from model.errors import ParameterError
from model.parameters import TerrainProperties, TerrainStatistics, path, terrain_statistics

DISTRIBUTIONS = ("lognormal", "truncnormal")
_POSITIVE = ("k_p", "m_m", "c", "K_w", "gamma")
_PHI_BOUNDS_RAD = (np.deg2rad(1.0), np.deg2rad(60.0))


def _draw(mean: float, sd: float, n: int, rng: np.random.Generator, distribution: str) -> np.ndarray:
    if distribution == "lognormal":
        sigma2 = np.log1p((sd / mean) ** 2)
        return rng.lognormal(np.log(mean) - sigma2 / 2, np.sqrt(sigma2), n)
    floor = 0.05 * mean
    out = rng.normal(mean, sd, n)
    bad = out < floor
    while bad.any():  # rejection sampling keeps the truncated-normal shape
        out[bad] = rng.normal(mean, sd, int(bad.sum()))
        bad = out < floor
    return out


@dataclass(frozen=True)
class TerrainProfile:
    """Terrain properties at survey stations ``x_m`` along the path (arrays of equal length).

    Parameters
    ----------
    condition : str
        Terrain condition, 'undrained' or 'drained'.
    x_m : numpy.ndarray
        Positions of the stations along the path [m].
    stations : TerrainProperties
        Properties at the stations (arrays, SI units).
    """

    condition: str
    x_m: np.ndarray
    stations: TerrainProperties

    @classmethod
    def draw(
        cls,
        condition: str,
        seed: int,
        *,
        length_m: float | None = None,
        n_stations: int | None = None,
        distribution: str = "lognormal",
    ) -> TerrainProfile:
        """Draw a profile for ``condition`` from Table 1, reproducibly from ``seed``.

        Parameters
        ----------
        condition : {'undrained', 'drained'}
            Terrain condition.
        seed : int
            Seed of the draw.
        length_m : float, optional
            Path length [m], > 0; default the test path's (200 m).
        n_stations : int, optional
            Number of stations, at least 2; default the test path's (15).
        distribution : {'lognormal', 'truncnormal'}, default 'lognormal'
            Distribution of the positive properties (see the module's notes).

        Returns
        -------
        TerrainProfile
            Stations spread evenly from 0 to ``length_m``.

        Raises
        ------
        ParameterError
            For a length <= 0, fewer than 2 stations or an unknown distribution or condition.
        """
        spec = path()
        length_m = spec.length_m if length_m is None else float(length_m)
        n_stations = spec.stations if n_stations is None else int(n_stations)
        if not length_m > 0:
            raise ParameterError(f"terrain: path length must be > 0 m, got {length_m}")
        if n_stations < 2:
            raise ParameterError(f"terrain: need at least 2 stations, got {n_stations}")
        if distribution not in DISTRIBUTIONS:
            raise ParameterError(
                f"terrain: unknown distribution {distribution!r} (expected {', '.join(DISTRIBUTIONS)})"
            )
        stats = terrain_statistics(condition)
        rng = np.random.default_rng([int(seed), 0x7E44A1])
        values = {}
        for f in fields(TerrainProperties):
            mean, sd = float(getattr(stats.mean, f.name)), float(getattr(stats.sd, f.name))
            if f.name in _POSITIVE:
                values[f.name] = _draw(mean, sd, n_stations, rng, distribution)
            else:
                values[f.name] = np.clip(rng.normal(mean, sd, n_stations), *_PHI_BOUNDS_RAD)
        x = np.linspace(0.0, length_m, n_stations)
        return cls(condition=condition, x_m=x, stations=TerrainProperties(**values))

    @classmethod
    def uniform(cls, stats: TerrainStatistics, length_m: float = 200.0) -> TerrainProfile:
        """A profile equal to the Table 1 means everywhere.

        Parameters
        ----------
        stats : TerrainStatistics
            Table 1 for one condition.
        length_m : float, default 200.0
            Path length [m].

        Returns
        -------
        TerrainProfile
            Two stations, at 0 and ``length_m``.
        """
        x = np.array([0.0, length_m])
        props = {f.name: np.full(2, float(getattr(stats.mean, f.name))) for f in fields(TerrainProperties)}
        return cls(condition=stats.condition, x_m=x, stations=TerrainProperties(**props))

    def at(self, x_m: np.ndarray | float) -> TerrainProperties:
        """Properties at positions ``x_m``, linearly interpolated between stations.

        Beyond the ends they are held constant.

        Parameters
        ----------
        x_m : numpy.ndarray or float
            Positions along the path [m].

        Returns
        -------
        TerrainProperties
            The properties, arrays of the shape of ``x_m``.
        """
        x = np.asarray(x_m, dtype=float)
        return TerrainProperties(
            **{
                f.name: np.interp(x, self.x_m, getattr(self.stations, f.name))
                for f in fields(TerrainProperties)
            }
        )
