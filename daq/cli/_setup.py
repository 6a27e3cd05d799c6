"""Shared set-up of the logger for ``run``, ``log`` and ``analyze``: scenario, calibration, sinks."""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

from daq.calibration import Calibration, load_calibration
from daq.cli._args import integer, number
from daq.comparison import ModelComparison, SiteSetup, tyre_setting
from model.constants import DEFAULT_SCENARIO
from model.reading import PRIMARY
from model.scenario import DISTANCE_M, SEED, Scenario, load_scenario


def add_pace_arguments(parser: argparse.ArgumentParser, *, realtime: bool) -> None:
    """``--realtime`` or ``--fast`` (one of them), into ``args.realtime``; ``realtime`` is the default."""
    pace = parser.add_mutually_exclusive_group()
    marks = {True: " (default)", False: ""}
    pace.add_argument(
        "--realtime", dest="realtime", action="store_true", help="paced in real time" + marks[realtime]
    )
    pace.add_argument(
        "--fast", dest="realtime", action="store_false", help="as fast as possible" + marks[not realtime]
    )
    parser.set_defaults(realtime=realtime)


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """``--scenario``, ``--seed``, ``--distance``, ``--calibration``."""
    parser.add_argument(
        "--scenario", default=None, help=f"scenario name or TOML file (default: {DEFAULT_SCENARIO})"
    )
    parser.add_argument("--seed", type=integer(SEED), help="seed of the run (default: the scenario's)")
    parser.add_argument("--distance", type=number(DISTANCE_M), metavar="M", help="path length [m]")
    parser.add_argument(
        "--calibration", default=None, metavar="FILE", help="calibration TOML (default: packaged)"
    )


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    return load_scenario(
        args.scenario or DEFAULT_SCENARIO,
        seed=args.seed,
        distance_m=args.distance,
        plant=getattr(args, "plant", None),
    )


def site_of(scenario: Scenario) -> SiteSetup:
    """What the logger is told about a scenario (never the plant's truth)."""
    return SiteSetup(
        load_n=scenario.load_n,
        inflation_reduction=scenario.inflation_reduction,
        condition=scenario.terrain,
        survey_seed=scenario.seed,
        path_length_m=scenario.distance_m,
    )


def calibration_for(site: SiteSetup, path: str | None) -> Calibration:
    """The calibration file, with the rolling radius of the comparison's tyre setting
    (:func:`daq.comparison.tyre_setting`, primary reading) when the file leaves it 0."""
    radius = tyre_setting(site, PRIMARY).rolling_radius_m
    return load_calibration(path, rolling_radius_m=float(radius))


@dataclass(frozen=True)
class RunSetup:
    """What ``run`` and ``log`` set the logger up with: the scenario, what the logger is told of it,
    the calibration, and where to record (None: ``--no-record``)."""

    scenario: Scenario
    site: SiteSetup
    calibration: Calibration
    record_path: Path | None

    @classmethod
    def from_args(cls, args: argparse.Namespace, record_prefix: str = "") -> RunSetup:
        """From the scenario, calibration and record options; the default recording is
        ``runs/<record_prefix><scenario>-<time>.mcap``."""
        scenario = scenario_from_args(args)
        site = site_of(scenario)
        record = args.record or default_record_path(record_prefix + scenario.name)
        return cls(
            scenario, site, calibration_for(site, args.calibration), None if args.no_record else record
        )

    @property
    def recording(self) -> str | None:
        """The recording's path for the summary."""
        return None if self.record_path is None else str(self.record_path)


def comparison_for(site: SiteSetup) -> ModelComparison:
    return ModelComparison(site)


def recording_metadata(calibration: Calibration, site: SiteSetup, scenario: Scenario | None) -> dict:
    """Metadata records of a recording: calibration, site and scenario (the Recorder adds the software)."""
    meta = {"calibration": calibration.as_metadata(), "site": site.as_metadata()}
    if scenario is not None:
        meta["scenario"] = {"name": scenario.name, "seed": str(scenario.seed)}
    return meta


def print_summary(summary: dict, as_json: bool) -> None:
    """The summary as one JSON object or as a table."""
    from daq.summary import format_table

    print(json.dumps(summary, sort_keys=True) if as_json else format_table(summary), flush=True)


def default_record_path(scenario_name: str) -> Path:
    """``runs/<scenario>-<UTC time>.mcap``, the name made safe (``../../x`` stays in ``runs/``)."""
    import time

    from daq.outputs import safe_name

    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    return Path("runs") / f"{safe_name(scenario_name)}-{stamp}.mcap"


def scenario_toml(scenario: Scenario) -> str:
    """The scenario as a scenario file (the recording's attachment; ``--scenario FILE`` reads it back)."""
    import tomli_w

    return tomli_w.dumps(scenario.as_dict())
