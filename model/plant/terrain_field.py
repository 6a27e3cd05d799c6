"""The ground under the wheel: the 15-station survey, the plant's fine-scale variability and obstacles.

The survey (``model.terrain.TerrainProfile``) gives Table 1 properties along the path; the plant adds a
multiplicative log-normal AR(1) strength factor (correlation length and CV in ``plant.toml``) and
stumps and logs placed by a Poisson process. Everything the physics step needs is precomputed once on
a grid of ``cell_m`` as plain Python lists, so a step is a list lookup. The rut list remembers the
sinkage left in each cell (a second pass over a rut does not compact it again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from model.parameters import terrain_statistics
from model.plant import soil
from model.plant.config import PlantSpec
from model.terrain import TerrainProfile

STREAM_FINE = 0x5012
STREAM_OBSTACLES = 0x0B57


@dataclass(frozen=True)
class Obstacle:
    """A stump or log.

    Parameters
    ----------
    kind : str
        ``"stump"`` or ``"log"``.
    start_m : float
        Start along the path [m].
    end_m : float
        End along the path [m].
    height_m : float
        Height above the surface [m].
    resistance : float
        Resistance per axle load [-].
    """

    kind: str
    start_m: float
    end_m: float
    height_m: float
    resistance: float


def draw_obstacles(length_m: float, diameter_m: float, spec: PlantSpec, seed: int) -> tuple[Obstacle, ...]:
    """Obstacles of a Poisson process of rate ``rate_per_m`` on [0, length_m], reproducibly from seed.

    Parameters
    ----------
    length_m : float
        Path length [m].
    diameter_m : float
        Wheel diameter D [m] (sets each obstacle's resistance).
    spec : PlantSpec
        The plant's constants.
    seed : int
        Seed of the run.

    Returns
    -------
    tuple of Obstacle
        The obstacles in order along the path.
    """
    o = spec.obstacles
    rng = np.random.default_rng([int(seed), STREAM_OBSTACLES])
    n = int(rng.poisson(o.rate_per_m * length_m))
    starts = np.sort(rng.uniform(0.0, length_m, n))
    lengths = rng.uniform(o.length_min_m, o.length_max_m, n)
    heights = rng.uniform(o.height_min_m, o.height_max_m, n)
    kinds = rng.choice(["stump", "log"], n)
    rho = soil.step_resistance_coefficient(heights, diameter_m)
    return tuple(
        Obstacle(str(k), float(s), float(s + ln), float(h), float(r))
        for k, s, ln, h, r in zip(kinds, starts, lengths, heights, rho, strict=True)
    )


def fine_strength(n: int, spec: PlantSpec, seed: int) -> np.ndarray:
    """Log-normal AR(1) factor with mean 1, CV ``fine_cv`` and correlation length along the grid.

    Parameters
    ----------
    n : int
        Number of grid cells.
    spec : PlantSpec
        The plant's constants.
    seed : int
        Seed of the run.

    Returns
    -------
    numpy.ndarray
        Strength factor per cell [-].
    """
    f = spec.terrain_field
    rng = np.random.default_rng([int(seed), STREAM_FINE])
    a = math.exp(-f.cell_m / f.correlation_length_m)
    drive = math.sqrt(1.0 - a * a) * rng.standard_normal(n)
    drive[0] /= math.sqrt(1.0 - a * a)  # start in the stationary state: e[0] ~ N(0, 1)
    from scipy.signal import lfilter  # imported when a field is built: scipy.signal is slow to import

    e = lfilter([1.0], [1.0, -a], drive)
    sigma = math.sqrt(math.log1p(f.fine_cv**2))
    return np.exp(sigma * e - sigma**2 / 2.0)


class TerrainField:
    """The prepared ground of one run for a tyre's mean and peak contact pressure.

    Parameters
    ----------
    profile : TerrainProfile
        The survey's Table 1 properties along the path.
    length_m : float
        Path length [m].
    pressure_pa : float
        Flat-contact (mean) pressure of the tyre [Pa].
    peak_pressure_pa : float
        Peak pressure of the tyre (which ruptures the mat) [Pa].
    diameter_m : float
        Wheel diameter D [m].
    spec : PlantSpec
        The plant's constants.
    seed : int
        Seed of the run.
    """

    def __init__(
        self,
        profile: TerrainProfile,
        length_m: float,
        pressure_pa: float,
        peak_pressure_pa: float,
        diameter_m: float,
        spec: PlantSpec,
        seed: int,
    ) -> None:
        f = spec.terrain_field
        self.cell_m = f.cell_m
        self.x0_m = -f.margin_m
        n = math.ceil((length_m + 2.0 * f.margin_m) / f.cell_m) + 1
        x = self.x0_m + f.cell_m * np.arange(n)
        props = profile.at(x)
        c, k_p, m_m, phi = (np.asarray(v, dtype=float) for v in (props.c, props.k_p, props.m_m, props.phi))
        strength = fine_strength(n, spec, seed)
        c_ref = float(terrain_statistics("undrained").mean.c)
        rupture = soil.mat_rupture_weight(peak_pressure_pa, c, c_ref, spec.soil)
        cohesion = c * strength * (1.0 - rupture * (1.0 - spec.soil.rupture_traction_factor))
        self.rupture: list[float] = rupture.tolist()
        self.z_static: list[float] = soil.static_sinkage(
            pressure_pa, k_p, m_m, rupture, strength, spec.soil
        ).tolist()
        self.mu: list[float] = soil.traction_coefficient(phi, rupture, strength, spec.soil).tolist()
        self.cohesion: list[float] = cohesion.tolist()
        self.k_w: list[float] = np.asarray(props.K_w, dtype=float).tolist()
        self.rut: list[float] = [0.0] * n
        self._last_cell = n - 1
        self.obstacles = draw_obstacles(length_m, diameter_m, spec, seed)
        obstacle_id = np.full(n, -1)
        for i, ob in enumerate(self.obstacles):
            obstacle_id[self.index(ob.start_m) : self.index(ob.end_m) + 1] = i
        self.obstacle_id: list[int] = obstacle_id.tolist()

    def index(self, x_m: float) -> int:
        """Grid cell of position ``x_m`` (clipped to the prepared ground).

        Parameters
        ----------
        x_m : float
            Position along the path [m].

        Returns
        -------
        int
            Index of the cell.
        """
        i = int((x_m - self.x0_m) / self.cell_m)
        if i < 0:
            return 0
        return i if i < self._last_cell else self._last_cell
