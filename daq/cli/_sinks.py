"""``--record`` and ``--rerun`` for the subcommands that log: build the pipeline's sinks."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import bridge.dbc
from daq.cli._setup import RunSetup, comparison_for, print_summary, recording_metadata, scenario_toml
from daq.comparison import SiteSetup
from daq.curves import surveyed_curve
from daq.dashboard import dashboard_from_args, parse_rerun_option
from daq.mcapio import Recorder
from daq.outputs import claim
from daq.pipeline import Pipeline, Sink
from daq.sinks import DashboardSink, RecorderSink
from daq.status import StatusSink

DBC_FILE = Path(bridge.dbc.__file__).with_name(bridge.dbc.DBC_RESOURCE)
#: how long the live recorder gathers its input before writing it [s of wall clock]: at bench P2's
#: 20 k frames/s a few times less of the logger's thread goes to the recording than with one write
#: per batch, at the cost of that much more a killed run can lose (its chunks close every 0.5 s)
LIVE_GATHER_S = 0.1


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    """``--record PATH`` and ``--no-record``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--record", type=Path, default=None, metavar="PATH", help="MCAP file to record (default under runs/)"
    )
    group.add_argument("--no-record", action="store_true", help="do not record")
    parser.add_argument(
        "--no-decoded",
        dest="record_decoded",
        action="store_false",
        help="record raw and derived channels only (the DBC is attached; about half the size)",
    )


def open_sinks(
    args: argparse.Namespace,
    record_path: Path | None,
    metadata: dict[str, dict[str, str]],
    scenario_toml: str | None,
    *,
    channel: str,
    live: bool,
    inputs: Sequence[Path] = (),
    site: SiteSetup | None = None,
) -> list[Sink]:
    """The recorder (unless ``record_path`` is None) and the dashboard ``--rerun`` asks for.

    Both outputs are claimed first (:func:`daq.outputs.claim`: not an input, no link, not an
    existing file without ``--force``); the default ``runs/`` folder is created (and said). With
    ``site`` the dashboard shows the path progress and the model's surveyed traction-slip curve.
    """
    sinks: list[Sink] = []
    force = getattr(args, "force", False)
    default = getattr(args, "record", None) is None  # runs/<scenario>-<time>.mcap: made if missing
    default_rrd = None if record_path is None else record_path.with_suffix(".rrd")
    mode, rrd = parse_rerun_option(args.rerun, default_rrd)
    if mode == "save":
        claim(rrd, force=force, inputs=inputs, make_parent=default and rrd == default_rrd)
    if record_path is not None:
        claim(record_path, force=force, inputs=inputs, make_parent=default)
        recorder = Recorder(
            record_path,
            can_channel=channel,
            dbc_path=DBC_FILE,
            scenario_toml=scenario_toml,
            metadata=metadata,
            clock=time.monotonic_ns if live else None,
            decoded=getattr(args, "record_decoded", True),
            overwrite=force,
        )
        sinks.append(RecorderSink(recorder, aligned=not live, gather_s=LIVE_GATHER_S if live else 0.0))
    if mode != "off":  # no dashboard, no rerun import
        path_length = None if site is None else site.path_length_m
        dashboard = dashboard_from_args(args, default_rrd, path_length_m=path_length)
        if site is not None:
            dashboard.log_model_curve(*surveyed_curve(site))
        sinks.append(DashboardSink(dashboard))
    return sinks


def print_outcome(summary: dict, sinks: Sequence[Sink], as_json: bool) -> None:
    """Print the summary, then raise the error that stopped an output (disk full), if any.

    The summary says it too (``recording_error``, ``dashboard_error``); what was written before the
    failure stays readable (:class:`~daq.sinks.RecorderSink`).
    """
    failures = []
    for key, kind in (("recording_error", RecorderSink), ("dashboard_error", DashboardSink)):
        failure = next((s.failure for s in sinks if isinstance(s, kind) and s.failure), None)
        if failure is not None:
            summary[key] = str(failure)
            failures.append(failure)
    print_summary(summary, as_json)
    if failures:
        raise failures[0]


def open_pipeline(
    args: argparse.Namespace, setup: RunSetup, *, channel: str, live: bool, status: bool = False
) -> Pipeline:
    """The logger of ``run`` and ``log``: the sinks of :func:`open_sinks` (the recording with the
    calibration, site and scenario), a terminal status line if ``status``, and the model
    comparison for the scenario's site; ``live`` (``log``) also makes the refits in a worker process."""
    metadata = recording_metadata(setup.calibration, setup.site, setup.scenario)
    sinks = open_sinks(
        args,
        setup.record_path,
        metadata,
        scenario_toml(setup.scenario),
        channel=channel,
        live=live,
        site=setup.site,
    )
    if status:
        sinks.append(StatusSink())
    return Pipeline(setup.calibration, comparison_for(setup.site), sinks, offload_refits=live)
