"""Live comparison of the measured windows with the papers' model.

For each window: the model's tractive force at the measured slip on the surveyed terrain at the
measured position (the 15-station profile of the scenario's site), the residual, the running
variability in the papers' sense (:func:`model.predict.variability_pct`), and the mobility verdict
(predicted sinkage vs critical sinkage and ground clearance, contact pressure vs the terrain's,
slip vs 40 %). The logger only knows what a field engineer knows: the load, the tyre setting and the
site survey (scenario metadata), never the plant's truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from daq.records import VERDICTS
from model.constants import WHEELS
from model.errors import ParameterError
from model.parameters import limits
from model.predict import Contact, contact_geometry, mobility, predict
from model.reading import Reading
from model.terrain import TerrainProfile
from model.tyre import tyre_contact

VERDICT_CODE = {name: code for code, name in enumerate(VERDICTS)}


@dataclass(frozen=True)
class SiteSetup:
    """What the logger is told about the test: load, tyre setting and the site survey."""

    load_n: float
    inflation_reduction: float
    condition: str
    survey_seed: int
    path_length_m: float

    def as_metadata(self) -> dict[str, str]:
        """The set-up as MCAP metadata (string to string)."""
        return {k: repr(v) if not isinstance(v, str) else v for k, v in self.__dict__.items()}

    @classmethod
    def from_metadata(cls, meta: dict[str, str]) -> SiteSetup:
        """Inverse of :meth:`as_metadata`; a missing or malformed key is a ParameterError."""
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


class ModelComparison:
    """Model prediction, residual, running variability and verdict for windows of measurements."""

    def __init__(self, site: SiteSetup, reading: Reading | None = None, critical_sinkage_m: float = 0.10):
        self.site = site
        self.reading = reading or Reading()
        tyre = tyre_contact(site.inflation_reduction, site.load_n / WHEELS)
        self.contact: Contact = contact_geometry(site.load_n, tyre.deflection_m, tyre.width_m, self.reading)
        self.profile = TerrainProfile.draw(site.condition, site.survey_seed, length_m=site.path_length_m)
        self.critical_sinkage_m = critical_sinkage_m
        self.limits = limits()
        self._abs_residual_sum = 0.0
        self._measured_sum = 0.0

    def compare(self, rows: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Model columns for measured ``rows`` (``slip``, ``tractive_force_n``, ``distance_m`` ...)."""
        slip = rows["slip"]
        n = slip.size
        usable = rows["slip_valid"] & (slip > 0) & (slip <= 1) & np.isfinite(rows["distance_m"])
        x = np.clip(np.nan_to_num(rows["distance_m"], nan=0.0), 0.0, self.site.path_length_m)
        terrain = self.profile.at(x)
        safe_slip = np.where(usable, slip, 0.5)
        pred = predict(safe_slip, terrain, self.contact, self.reading)
        mob = mobility(pred, safe_slip, self.limits, self.critical_sinkage_m)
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

    @property
    def variability_pct(self) -> float:
        """Variability of the prediction over the measurement so far [%] (NaN before any pair)."""
        return 100.0 * self._abs_residual_sum / self._measured_sum if self._measured_sum else float("nan")
