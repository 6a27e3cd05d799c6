"""Live comparison of the measured windows with the papers' model.

For each window: the model's tractive force at the measured slip on the surveyed terrain at the
measured position (the 15-station profile of the scenario's site), the residual, the running
variability in the papers' sense (:func:`model.predict.variability_pct`), and the mobility verdict
(predicted sinkage vs critical sinkage and ground clearance, contact pressure vs the terrain's,
slip vs 40 %). The logger only knows what a field engineer knows: the load, the tyre setting and the
site survey (scenario metadata), never the plant's truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from daq.mobility import RunMobility
from daq.records import VERDICT_CODE, VERDICTS
from model.errors import ParameterError
from model.parameters import limits
from model.predict import Contact, contact_geometry, mobility, predict
from model.reading import Reading
from model.terrain import TerrainProfile
from model.tyre import TyreContact, tyre_contact


@dataclass(frozen=True)
class SiteSetup:
    """What the logger is told about the test: load, tyre setting and the site survey.

    Parameters
    ----------
    load_n : float
        Vehicle load W [N].
    inflation_reduction : float
        Tyre inflation reduction [-].
    condition : str
        Terrain condition of the site.
    survey_seed : int
        Seed of the site survey (the 15-station terrain profile).
    path_length_m : float
        Length of the test path [m].
    """

    load_n: float
    inflation_reduction: float
    condition: str
    survey_seed: int
    path_length_m: float

    def as_metadata(self) -> dict[str, str]:
        """The set-up as MCAP metadata (string to string).

        Returns
        -------
        dict of str to str
            Field name to its value (numbers as their ``repr``).
        """
        return {k: repr(v) if not isinstance(v, str) else v for k, v in self.__dict__.items()}

    @classmethod
    def from_metadata(cls, meta: dict[str, str]) -> SiteSetup:
        """Inverse of :meth:`as_metadata`.

        Parameters
        ----------
        meta : dict of str to str
            The set-up's MCAP metadata.

        Returns
        -------
        SiteSetup
            The set-up it records.

        Raises
        ------
        model.errors.ParameterError
            For a missing or malformed key.
        """
        try:
            return cls(
                load_n=float(meta["load_n"]),
                inflation_reduction=float(meta["inflation_reduction"]),
                condition=meta["condition"],
                survey_seed=int(meta["survey_seed"]),
                path_length_m=float(meta["path_length_m"]),
            )
        except KeyError as exc:
            raise ParameterError(f"site metadata: missing key {exc.args[0]!r}") from None
        except ValueError as exc:
            raise ParameterError(f"site metadata: {exc}") from None


def tyre_setting(site: SiteSetup, reading: Reading) -> TyreContact:
    """The tyre of the live comparison.

    The tyre law (``model/tyre.py``, ``docs/plant.md``) at the site's inflation reduction under the
    load of one patch, W / ``reading.n_share``.

    Parameters
    ----------
    site : SiteSetup
        The test's set-up.
    reading : model.reading.Reading
        The reading of the papers' model.

    Returns
    -------
    model.tyre.TyreContact
        The tyre's contact (deflection, width).
    """
    return tyre_contact(site.inflation_reduction, site.load_n / reading.n_share)


@dataclass
class _ModelTotals:
    """Run totals of the model's checks over the windows that have a verdict."""

    windows: int = 0
    failed: dict[str, int] = field(default_factory=lambda: dict.fromkeys(_CHECKS, 0))
    verdicts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(VERDICTS, 0))
    max_sinkage_m: float = float("nan")
    max_slip: float = float("nan")
    worst_deficit_n: float = float("nan")


_CHECKS = ("pressure_ok", "sinkage_ok", "clearance_ok", "slip_ok", "traction_ok")


class ModelComparison:
    """Model prediction, residual, running variability and verdict for windows of measurements.

    The model is set up as ``lgp30 model`` sets it up, from one :class:`~model.reading.Reading`: the
    load per patch is W / ``n_share``, the critical sinkage the reading's, the contact patch
    :func:`~model.predict.contact_geometry` of the tyre law's deflection and width
    (:func:`tyre_setting`).

    Parameters
    ----------
    site : SiteSetup
        The test's set-up.
    reading : model.reading.Reading, optional
        The reading of the papers' model (default: ``Reading()``).
    """

    def __init__(self, site: SiteSetup, reading: Reading | None = None):
        self.site = site
        self.reading = reading or Reading()
        tyre = tyre_setting(site, self.reading)
        self.contact: Contact = contact_geometry(site.load_n, tyre.deflection_m, tyre.width_m, self.reading)
        self.profile = TerrainProfile.draw(site.condition, site.survey_seed, length_m=site.path_length_m)
        self.limits = limits()
        self._abs_residual_sum = 0.0
        self._measured_sum = 0.0
        self._totals = _ModelTotals()

    def compare(self, rows: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Model columns for measured ``rows``.

        Parameters
        ----------
        rows : dict of str to numpy.ndarray
            Measured window columns (``slip``, ``slip_valid``, ``tractive_force_n``, ``force_valid``,
            ``distance_m`` ...).

        Returns
        -------
        dict of str to numpy.ndarray
            Model force [N], residual [N], running variability [%], predicted sinkage [m], contact and
            terrain pressure [Pa], the checks and the verdict code, one value per window.
        """
        slip = rows["slip"]
        n = slip.size
        usable = rows["slip_valid"] & (slip > 0) & (slip <= 1) & np.isfinite(rows["distance_m"])
        x = np.clip(np.nan_to_num(rows["distance_m"], nan=0.0), 0.0, self.site.path_length_m)
        terrain = self.profile.at(x)
        safe_slip = np.where(usable, slip, 0.5)
        pred = predict(safe_slip, terrain, self.contact, self.reading)
        mob = mobility(pred, safe_slip, self.limits, self.reading)
        model_force = np.where(usable, pred.tractive_force_n, np.nan)
        both = usable & rows["force_valid"]
        residual = np.where(both, rows["tractive_force_n"] - model_force, np.nan)
        variability = np.full(n, np.nan)
        for i in np.flatnonzero(both):  # running sums: one pass, cheap per window
            self._abs_residual_sum += abs(float(residual[i]))
            self._measured_sum += float(rows["tractive_force_n"][i])
            variability[i] = 100.0 * self._abs_residual_sum / self._measured_sum
        verdict = np.array(
            [VERDICT_CODE.get(str(v), VERDICT_CODE["unknown"]) for v in np.broadcast_to(mob.verdict, (n,))],
            np.uint8,
        )
        verdict = np.where(usable, verdict, VERDICT_CODE["unknown"]).astype(np.uint8)
        self._fold(usable, slip, pred, mob, verdict)
        return {
            "model_force_n": model_force,
            "residual_n": residual,
            "variability_pct": variability,
            "predicted_sinkage_m": np.broadcast_to(pred.sinkage_m, (n,)).astype(float),
            "contact_pressure_pa": np.broadcast_to(pred.contact_pressure_pa, (n,)).astype(float),
            "terrain_pressure_pa": np.broadcast_to(pred.terrain_pressure_pa, (n,)).astype(float),
            "sinkage_ok": np.broadcast_to(mob.sinkage_ok, (n,)).astype(bool),
            "clearance_ok": np.broadcast_to(mob.clearance_ok, (n,)).astype(bool),
            "pressure_ok": np.broadcast_to(mob.pressure_ok, (n,)).astype(bool),
            "slip_ok": np.where(usable, np.broadcast_to(mob.slip_ok, (n,)), False),
            "verdict": verdict,
        }

    def _fold(self, usable: np.ndarray, slip: np.ndarray, pred, mob, verdict: np.ndarray) -> None:
        """Add the usable windows to the run totals of the checks."""
        t = self._totals
        if not usable.any():
            return
        t.windows += int(usable.sum())
        for name in _CHECKS:
            t.failed[name] += int(
                np.count_nonzero(usable & ~np.broadcast_to(getattr(mob, name), usable.shape))
            )
        for code, count in enumerate(np.bincount(verdict[usable], minlength=len(VERDICTS))):
            t.verdicts[VERDICTS[code]] += int(count)
        z0 = np.broadcast_to(pred.sinkage_m, usable.shape)[usable]
        deficit = np.broadcast_to(pred.total_resistance_n - pred.tractive_force_n, usable.shape)[usable]
        t.max_sinkage_m = float(np.fmax(t.max_sinkage_m, z0.max()))
        t.max_slip = float(np.fmax(t.max_slip, slip[usable].max()))
        t.worst_deficit_n = float(np.fmax(t.worst_deficit_n, deficit.max()))

    def run_mobility(self) -> RunMobility:
        """The model's verdict of the run and which checks failed.

        The verdict is the run's most frequent window verdict; each failed check says by how much and in
        how many of the windows.

        Returns
        -------
        daq.mobility.RunMobility
            Verdict and reasons.
        """
        t = self._totals
        known = {k: v for k, v in t.verdicts.items() if v and k != "unknown"}
        if not known:
            return RunMobility("unknown", ["no window with a valid slip"])

        def share(name: str) -> str:
            return f"in {100 * t.failed[name] / t.windows:.0f} % of the windows"

        lim = self.limits
        why = {
            "pressure_ok": (
                f"ground pressure {self.contact.contact_pressure_pa / 1e3:.1f} kPa "
                f"> {lim.critical_pressure_pa / 1e3:.0f} kPa"
            ),
            "sinkage_ok": (
                f"sinkage {t.max_sinkage_m:.3f} m > {self.reading.critical_sinkage_m:.2f} m critical "
                f"{share('sinkage_ok')}"
            ),
            "clearance_ok": (
                f"sinkage {t.max_sinkage_m:.3f} m >= ground clearance {lim.ground_clearance_m:.2f} m "
                f"{share('clearance_ok')}"
            ),
            "slip_ok": (
                f"slip {100 * t.max_slip:.0f} % > {100 * lim.critical_slip:.0f} % critical {share('slip_ok')}"
            ),
            "traction_ok": (
                f"traction short of the motion resistance by up to {t.worst_deficit_n / 1e3:.1f} kN "
                f"{share('traction_ok')}"
            ),
        }
        reasons = [text for check, text in why.items() if t.failed[check]]
        return RunMobility(max(known, key=lambda k: known[k]), reasons or ["every check passed"])

    def setup(self) -> dict[str, float | int]:
        """The model set-up of the comparison, for the summary.

        Returns
        -------
        dict of str to float or int
            Load per patch [N], number of patches, the tyre law's deflection [m] and width [m]
            (:func:`tyre_setting`), the contact length (Eq 11) [m], critical sinkage [m].
        """
        return {
            "load_per_patch_n": self.contact.load_per_patch_n,
            "n_patches": self.contact.n_patches,
            "deflection_m": round(self.contact.delta, 5),
            "width_m": round(self.contact.B, 5),
            "contact_length_m": round(self.contact.H, 5),
            "critical_sinkage_m": self.reading.critical_sinkage_m,
        }

    @property
    def variability_pct(self) -> float:
        """Variability of the prediction over the measurement so far [%] (NaN before any pair)."""
        return 100.0 * self._abs_residual_sum / self._measured_sum if self._measured_sum else float("nan")
