"""The traction-slip plane of the dashboard: slip [%] across, tractive force [kN] up, drawn axes.

Rerun's 2-D view has image coordinates (y down, no axis ticks), so the plane maps (slip, force) to
view units itself and draws its own frame, ticks and labels as static line strips and points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Width and height of the plotting area [view units].
WIDTH = 800.0
HEIGHT = 500.0


@dataclass(frozen=True)
class Plane:
    """Axis limits of the plane: slip 0..``slip_max_pct`` [%], force 0..``force_max_kn`` [kN].

    Parameters
    ----------
    slip_max_pct : float, optional
        Right end of the slip axis [%].
    force_max_kn : float, optional
        Top of the force axis [kN].
    """

    slip_max_pct: float = 80.0
    force_max_kn: float = 20.0

    @classmethod
    def for_curve(cls, force_n: np.ndarray, slip_max_pct: float = 80.0) -> Plane:
        """Limits that hold ``force_n`` [N] (a model curve) with a margin, in whole 5 kN steps.

        Parameters
        ----------
        force_n : numpy.ndarray
            Tractive force of the curve [N].
        slip_max_pct : float, optional
            Right end of the slip axis [%].

        Returns
        -------
        Plane
            The limits.
        """
        finite = np.asarray(force_n, dtype=float)
        finite = finite[np.isfinite(finite)]
        top = float(finite.max()) * 1e-3 * 1.4 if finite.size else 20.0
        return cls(slip_max_pct, max(5.0, 5.0 * math.ceil(top / 5.0)))

    def positions(self, slip: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """View positions of slip and tractive force.

        Values off the plane are drawn at its edge, so a start-up spike stays visible without crushing the
        scale.

        Parameters
        ----------
        slip : numpy.ndarray
            Slips [-].
        force_n : numpy.ndarray
            Tractive forces [N].

        Returns
        -------
        numpy.ndarray
            Positions [view units], shape (n, 2).
        """
        x = np.clip(np.asarray(slip, dtype=float) * 100.0 / self.slip_max_pct, 0.0, 1.0) * WIDTH
        y = np.clip(np.asarray(force_n, dtype=float) * 1e-3 / self.force_max_kn, 0.0, 1.0) * HEIGHT
        return np.column_stack([x, -y])

    def frame(self) -> list[np.ndarray]:
        """The axes and the grid lines as line strips [view units].

        Returns
        -------
        list of numpy.ndarray
            One (k, 2) array of points per strip.
        """
        strips = [np.array([[0.0, -HEIGHT], [0.0, 0.0], [WIDTH, 0.0]])]
        for x in self._slip_ticks()[1:]:
            strips.append(
                np.array([[x * WIDTH / self.slip_max_pct, 0.0], [x * WIDTH / self.slip_max_pct, -HEIGHT]])
            )
        for f in self._force_ticks()[1:]:
            y = -f * HEIGHT / self.force_max_kn
            strips.append(np.array([[0.0, y], [WIDTH, y]]))
        return strips

    def tick_labels(self) -> tuple[np.ndarray, list[str]]:
        """Positions and texts of the tick labels and the axis titles.

        Returns
        -------
        positions : numpy.ndarray
            Label positions [view units], shape (n, 2).
        labels : list of str
            Their texts.
        """
        points, labels = [], []
        for x in self._slip_ticks():
            points.append((x * WIDTH / self.slip_max_pct, 28.0))
            labels.append(f"{x:g}")
        for f in self._force_ticks():
            points.append((-40.0, -f * HEIGHT / self.force_max_kn))
            labels.append(f"{f:g}")
        points += [(WIDTH / 2.0, 70.0), (-40.0, -HEIGHT - 45.0)]
        labels += ["slip i [%]", "F_t [kN]"]
        return np.array(points), labels

    def _slip_ticks(self) -> np.ndarray:
        return np.arange(0.0, self.slip_max_pct + 1e-9, 10.0)

    def _force_ticks(self) -> np.ndarray:
        step = 5.0 if self.force_max_kn > 10.0 else 2.0
        return np.arange(0.0, self.force_max_kn + 1e-9, step)
