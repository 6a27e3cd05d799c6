"""Soil quantities identified from the logger's windows as they arrive, and how far the model follows.

Each mobile window with a valid force and slip (true speed >= 0.3 m/s, slip in (0, 1)) joins the fit
of ``model.identify.fit_traction``. The estimate is refitted, warm-started from the last refit
(:func:`next_fit`), when the windows used have grown by at least ``REFIT_MIN_WINDOWS`` and by
``REFIT_GROWTH`` (so the total work stays proportional to the windows, and the logger keeps its
real-time budget). The schedule depends only on the windows, in their order, so ``lgp30 analyze``
ends with the live run's result. Without a pool the refits are made in :meth:`LiveIdentification.add`;
with one (the live logger's worker process, :func:`daq.offload.single_worker`) ``add`` only submits
them, and each is returned once it has landed (by ``add``, :meth:`LiveIdentification.landed` or
:meth:`LiveIdentification.wait`, in order); the worker keeps the chain of warm starts, so the refits
are the same, bit for bit. Should the worker die or a refit fail there, the refits not landed and all
later ones are made in this process (the windows are all here): none is lost.
At the end: the final fit over all windows, one fit per survey station (the windows nearest to it
along the path), and the adequacy of the model (the papers' variability with the surveyed and with
the fitted quantities, over the same windows). The fit weights each window by its effective
variance, with the slip's random error from the radar's (``daq/identification.toml``, :func:`slip_sd`).
"""

from __future__ import annotations

import importlib
import math
from array import array
from collections import deque
from collections.abc import Callable
from concurrent.futures import Executor, Future

import numpy as np

from daq.calibration import Calibration
from daq.mobility import MOVING_SPEED_MPS
from daq.records import WindowBatch
from model.identify import (
    IDENTIFIED,
    MIN_WINDOWS,
    TractionFit,
    fit_traction,
    lumped_soil,
    reported,
    traction_model,
)
from model.predict import Contact, model_constants, variability_pct
from model.reading import Reading
from model.terrain import TerrainProfile
from model.tomlfile import read_packaged_toml

REFIT_MIN_WINDOWS = 50
REFIT_GROWTH = 2.0

#: the last refit made in this process as a pool's worker (its tasks run one at a time, in order)
_worker_fit: TractionFit | None = None


def force_systematic() -> float:
    """Relative standard uncertainty of the measured force's zero and scale [-].

    Returns
    -------
    float
        The uncertainty, from ``daq/identification.toml``.
    """
    return float(read_packaged_toml("daq", "identification.toml")["force_systematic"])


def slip_sd(calibration: Calibration) -> float:
    """Random error of a window's slip [-]: radar_rms_per_window / sqrt(gate windows).

    The (1 - i) factor of the error at slip i is left out (conservative by at most 1 - i).

    Parameters
    ----------
    calibration : daq.calibration.Calibration
        The logger's calibration (its gate).

    Returns
    -------
    float
        Standard deviation of a window's slip [-].
    """
    radar = float(read_packaged_toml("daq", "identification.toml")["radar_rms_per_window"])
    return radar / math.sqrt(calibration.gate_windows)


def adequate_variability_pct() -> float:
    """Largest fitted variability [%] at which the model's shape counts as following the run.

    Returns
    -------
    float
        The variability [%].
    """
    return float(model_constants()["identification"]["adequate_variability_pct"])


def next_fit(
    slip: np.ndarray,
    force: np.ndarray,
    warm: TractionFit | None,
    law: str,
    slip_sd: float,
    force_systematic: float,
) -> TractionFit:
    """Fit, warm-started from the values and sigma_F of ``warm`` where it identified them.

    Parameters
    ----------
    slip : numpy.ndarray
        Slips of the windows [-].
    force : numpy.ndarray
        Tractive forces of the windows [N].
    warm : model.identify.TractionFit or None
        The fit to warm-start from (None, or not identified: a cold start).
    law : str
        The shear law of the fit.
    slip_sd : float
        Random error of a window's slip [-].
    force_systematic : float
        Relative standard uncertainty of the force's zero and scale [-].

    Returns
    -------
    model.identify.TractionFit
        The fit.
    """
    if warm is None or not warm.identified:
        return fit_traction(slip, force, law, None, slip_sd, force_systematic)
    start = (warm.values["traction_capacity_n"], warm.values["shear_slip_scale"])
    return fit_traction(slip, force, law, start, slip_sd, force_systematic, warm.sigma_f_n)


def _refit_in_worker(
    slip: np.ndarray, force: np.ndarray, first: bool, law: str, slip_sd: float, force_systematic: float
) -> TractionFit:
    """A pool's task: the next refit of the chain, warm-started from the worker's last (``first``: cold)."""
    global _worker_fit
    _worker_fit = next_fit(slip, force, None if first else _worker_fit, law, slip_sd, force_systematic)
    return _worker_fit


def _import_optimiser() -> None:
    """A pool's task: import the fit's optimiser before the first refit needs it."""
    importlib.import_module("scipy.optimize")


class LiveIdentification:
    """Windows in (:meth:`add`), refitted estimates out; :meth:`summary` for the run's JSON.

    Parameters
    ----------
    profile : model.terrain.TerrainProfile
        The site's surveyed terrain profile.
    contact : model.predict.Contact
        The contact geometry of the model.
    reading : model.reading.Reading
        The reading of the papers' model (its shear law).
    slip_sd : float, optional
        Random error of a window's slip [-] (:func:`slip_sd`).
    force_systematic : float, optional
        Relative standard uncertainty of the force's zero and scale [-] (:func:`force_systematic`).
    pool : concurrent.futures.Executor, optional
        Where the refits are made (:func:`daq.offload.single_worker`: one worker, tasks in order),
        serving this identification alone while its refits are pending; None: in :meth:`add`. The
        caller shuts it down.
    """

    def __init__(
        self,
        profile: TerrainProfile,
        contact: Contact,
        reading: Reading,
        slip_sd: float = 0.0,
        force_systematic: float = 0.0,
        pool: Executor | None = None,
    ) -> None:
        self.profile = profile
        self.law = reading.shear
        self.slip_sd = slip_sd
        self.force_systematic = force_systematic
        capacity, scale = lumped_soil(profile.stations, contact, reading)
        self.survey = {"traction_capacity_n": np.asarray(capacity), "shear_slip_scale": np.asarray(scale)}
        # appended as windows arrive; the fits get copies (np.array), since a view (np.frombuffer) that a
        # fit's reference cycle keeps alive until garbage collection forbids the next append (BufferError)
        self._slip, self._force = array("d"), array("d")
        self._distance, self._model = array("d"), array("d")
        self._next = MIN_WINDOWS
        #: the last refit landed
        self.fit: TractionFit | None = None
        self._pool = pool
        # refits due, in order: (end time [ns] of the last window, windows used, the pool's task or None)
        self._due: deque[tuple[int, int, Future | None]] = deque()
        self._landed: list[tuple[int, TractionFit]] = []  # landed, not yet returned
        # the fit's optimiser, imported now (set-up), not by the first refit: its ~1 s import would
        # stall a live logger there and leave its windows that much late (here it makes the refits
        # should the pool fail)
        importlib.import_module("scipy.optimize")
        self._submit(_import_optimiser)  # the worker's, too

    def add(self, w: WindowBatch) -> list[tuple[int, TractionFit]]:
        """Fold in windows.

        Parameters
        ----------
        w : daq.records.WindowBatch
            The windows.

        Returns
        -------
        list of tuple of (int, model.identify.TractionFit)
            The refits landed by now (without a pool: those these windows triggered), in order, each
            with the end time [ns] of its last window.
        """
        with np.errstate(invalid="ignore"):
            use = (
                w.force_valid
                & w.slip_valid
                & (w.v_true_mps >= MOVING_SPEED_MPS)
                & (w.slip > 0)
                & (w.slip < 1)
                & np.isfinite(w.tractive_force_n)
                & np.isfinite(w.distance_m)
            )
        rows = np.flatnonzero(use)
        done = 0
        while done < rows.size:
            # the windows up to the next refit (or all that are left), appended at once
            take = min(rows.size - done, max(self._next - len(self._slip), 1))
            part = rows[done : done + take]
            for column, values in (
                (self._slip, w.slip),
                (self._force, w.tractive_force_n),
                (self._distance, w.distance_m),
                (self._model, w.model_force_n),
            ):
                column.frombytes(np.ascontiguousarray(values[part], dtype=np.float64).tobytes())
            done += take
            if len(self._slip) >= self._next:
                self._schedule(int(w.t_ns[part[-1]]))
        return self.landed()

    def _schedule(self, t_ns: int) -> None:
        """A refit over the windows so far is due: submitted to the pool, if any, else made on landing."""
        n = len(self._slip)
        self._next = max(n + REFIT_MIN_WINDOWS, math.ceil(REFIT_GROWTH * n))
        first = self.fit is None and not self._due  # no refit before this one: the worker's chain starts
        task = self._submit(_refit_in_worker, *self._inputs(n), first, *self._fit_options())
        self._due.append((t_ns, n, task))

    def _submit(self, task: Callable[..., object], *args: object) -> Future | None:
        """``task(*args)`` submitted to the pool; None without one (a failed pool is dropped)."""
        if self._pool is None:
            return None
        try:
            return self._pool.submit(task, *args)
        except RuntimeError:  # the worker died (BrokenProcessPool) or the pool was shut down
            self._pool = None
            return None

    def _inputs(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the slips and forces of the first ``n`` windows."""
        return np.array(self._slip[:n]), np.array(self._force[:n])

    def _fit_options(self) -> tuple[str, float, float]:
        return self.law, self.slip_sd, self.force_systematic

    def _land(self, block: bool) -> None:
        """Land the refits due, in order: the pool's as they are done (``block``: all, waiting), the
        others made here; a failed task drops the pool, and it and every later refit are made here."""
        while self._due:
            t_ns, n, task = self._due[0]
            if task is None or self._pool is None:  # no pool, or it failed: made here
                fit = self._fit(*self._inputs(n), self.fit)
            elif not (block or task.done()):
                return
            else:
                try:
                    fit = task.result()
                except Exception:  # the worker died (BrokenProcessPool) or the fit raised there
                    self._pool = None
                    continue
            self._due.popleft()
            self.fit = fit
            self._landed.append((t_ns, fit))

    def landed(self) -> list[tuple[int, TractionFit]]:
        """The refits landed since :meth:`add`, :meth:`wait` or the last call, without waiting.

        Returns
        -------
        list of tuple of (int, model.identify.TractionFit)
            The refits, in order, each with the end time [ns] of its last window.
        """
        return self._take(block=False)

    def wait(self) -> list[tuple[int, TractionFit]]:
        """Wait for every refit due; return those landed since :meth:`add`, :meth:`landed` or the last call.

        Returns
        -------
        list of tuple of (int, model.identify.TractionFit)
            The refits, in order, each with the end time [ns] of its last window.
        """
        return self._take(block=True)

    def _take(self, block: bool) -> list[tuple[int, TractionFit]]:
        self._land(block)
        out, self._landed = self._landed, []
        return out

    def final(self) -> TractionFit:
        """The fit over all windows (warm-started from the last refit, waited for if pending).

        Returns
        -------
        model.identify.TractionFit
            The fit.
        """
        self._land(block=True)
        return self._fit(np.array(self._slip), np.array(self._force), self.fit)

    def _fit(self, slip: np.ndarray, force: np.ndarray, warm: TractionFit | None) -> TractionFit:
        return next_fit(slip, force, warm, *self._fit_options())

    def by_station(self, warm: TractionFit) -> list[dict]:
        """One fit per survey station over the windows nearest to it, beside the survey's values.

        Parameters
        ----------
        warm : model.identify.TractionFit
            The fit to warm-start from.

        Returns
        -------
        list of dict
            One entry per station: its index, position [m], fit, survey values and fitted variability [%].
        """
        x = self.profile.x_m
        edges = (x[1:] + x[:-1]) / 2.0
        station = np.searchsorted(edges, np.array(self._distance))
        slip, force = np.array(self._slip), np.array(self._force)
        out = []
        for k, x_k in enumerate(x.tolist()):
            rows = station == k
            fit = self._fit(slip[rows], force[rows], warm)
            out.append(
                {
                    "station": k,
                    "x_m": round(x_k, 3),
                    **fit.as_dict(),
                    "survey": {name: reported(float(self.survey[name][k])) for name in IDENTIFIED},
                    "variability_pct_fitted": _round(fit.variability_pct),
                }
            )
        return out

    def summary(self) -> dict:
        """``identified``, ``identified_by_station`` and ``adequacy`` of the run's JSON.

        Returns
        -------
        dict
            The three entries.
        """
        fit = self.final()
        force = np.array(self._force)
        survey = variability_pct(force, np.array(self._model)) if force.size else math.nan
        fitted = fit.variability_pct
        adequacy = {
            "variability_pct_survey": _round(survey),
            "variability_pct_fitted": _round(fitted),
            "windows": int(force.size),
            "follows": None if not math.isfinite(fitted) else fitted <= adequate_variability_pct(),
            "statement": statement(fitted),
        }
        return {
            "identified": fit.as_dict(),
            "identified_by_station": self.by_station(fit),
            "adequacy": adequacy,
        }


def statement(fitted_pct: float) -> str:
    """The plain sentence on whether the model's traction-slip shape can follow the run.

    Parameters
    ----------
    fitted_pct : float
        The fitted variability [%] (NaN: too few windows).

    Returns
    -------
    str
        The sentence.
    """
    if not math.isfinite(fitted_pct):
        return "too few windows to fit the model's traction-slip curve"
    if fitted_pct > adequate_variability_pct():
        return f"the model's traction-slip shape cannot follow this run: best fit still {fitted_pct:.1f} %"
    return f"the model's traction-slip shape follows this run: best fit {fitted_pct:.1f} %"


def fitted_curve(slip: np.ndarray, identified: dict, law: str = "wong_peaked") -> np.ndarray:
    """The best-fit tractive force at ``slip`` from the summary's ``identified``.

    Parameters
    ----------
    slip : numpy.ndarray
        Slips [-].
    identified : dict
        The summary's ``identified`` entry.
    law : str, optional
        The shear law of the fit.

    Returns
    -------
    numpy.ndarray
        Tractive force [N] at each slip (NaN if nothing was identified).
    """
    params = identified["parameters"]
    if not all(name in params for name in IDENTIFIED):
        return np.full(np.shape(slip), np.nan)
    return traction_model(
        slip, params["traction_capacity_n"]["value"], params["shear_slip_scale"]["value"], law
    )


def _round(x: float, digits: int = 3) -> float | None:
    return round(x, digits) if math.isfinite(x) else None
