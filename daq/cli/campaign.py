"""``lgp30 campaign``: every (scenario, seed) through the whole chain, with the campaign's statistics.

Runs go to worker processes (default: all cores) or, with ``--dask ADDRESS``, to a Dask cluster.
Each finished run is stored in ``--out DIR`` at once, so rerunning the same command after an
interrupt runs only the rest. Then the per-scenario table (CSV, Parquet, JSON), the figures and
the runs each of the papers' comparisons needs are written (see :mod:`daq.campaign`).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from daq.campaign.plan import MATRICES, Settings, plan
from daq.cli._args import add_protocol_argument
from model.errors import ParameterError

if TYPE_CHECKING:
    from tqdm import tqdm

# the runs, the statistics and the figures are imported by run(): ``lgp30 campaign --help`` stays light
NAME = "campaign"
HELP = "run many (scenario, seed) pairs through the whole chain: table, figures and runs needed"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 campaign``: the runs, where they run, the directory and the output.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--scenarios", nargs="+", metavar="NAME", help="scenario names or TOML files")
    which.add_argument("--matrix", choices=sorted(MATRICES), help="a named test matrix (default: papers)")
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="N",
        help="N seeds per scenario, from its own on (default 1)",
    )
    seeds.add_argument("--seed-list", type=int, nargs="+", metavar="SEED", help="these seeds")
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, default=None, metavar="N", help="worker processes (default: all cores)"
    )
    where.add_argument("--dask", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("campaign"),
        metavar="DIR",
        help="campaign directory (default campaign/)",
    )
    parser.add_argument("--record", action="store_true", help="record each run's MCAP under DIR/recordings/")
    parser.add_argument(
        "--distance", type=float, default=None, metavar="M", help="path length of every run [m]"
    )
    parser.add_argument("--calibration", default=None, metavar="FILE", help="calibration TOML of every run")
    add_protocol_argument(parser)
    parser.add_argument("--force", action="store_true", help="write into a DIR that is not this campaign's")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")


def _progress(total: int, initial: int) -> tqdm:
    """The progress bar on stderr (runs done, ETA, failures); off where stderr is not a terminal."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", desc="campaign", file=sys.stderr, disable=None)


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 campaign``: the runs not yet stored in DIR, then the table, figures and result.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status: 0, or 1 if a run failed.

    Raises
    ------
    model.errors.ParameterError
        For ``--workers`` below 1.
    KeyboardInterrupt
        On Ctrl-C, SIGINT or SIGTERM, once the stored runs are reported (the same command resumes).
    """
    from daq.campaign import execute, store, table

    calibration = None if args.calibration is None else os.path.abspath(args.calibration)
    settings = Settings(args.distance, calibration, args.protocol)
    scenarios = args.scenarios or list(MATRICES[args.matrix or "papers"])
    tasks = plan(scenarios, args.seeds, args.seed_list, settings)
    workers = execute.default_workers() if args.workers is None else args.workers
    if workers < 1:
        raise ParameterError(f"--workers: must be at least 1, got {workers}")
    runs = store.CampaignStore(args.out, settings, force=args.force)
    results = {t.key: r for t in tasks if (r := runs.load(t)) is not None}
    todo = [t for t in tasks if t.key not in results]
    record_dir = args.out.resolve() / "recordings" if args.record else None
    if record_dir is not None:
        record_dir.mkdir(parents=True, exist_ok=True)
    where = f"Dask at {args.dask}" if args.dask else f"{workers} worker(s)"
    print(
        f"lgp30 campaign: {len(tasks)} runs, {len(results)} stored in {args.out}, "
        f"{len(todo)} to run on {where}",
        file=sys.stderr,
    )
    failures: dict[str, str] = {}
    started = time.perf_counter()
    with _progress(len(tasks), len(results)) as bar:

        def on_result(result: dict) -> None:
            if "error" in result:
                failures[result["key"]] = result["error"]
                bar.write(f"lgp30 campaign: run {result['key']} failed: {result['error']}", file=sys.stderr)
            else:
                runs.save(result)
                results[result["key"]] = result
            bar.update()
            bar.set_postfix(failures=len(failures))

        try:
            with _signals_interrupt():
                if args.dask:
                    execute.run_dask(todo, settings, record_dir, on_result, args.dask)
                else:
                    execute.run_local(todo, settings, record_dir, on_result, workers)
        except KeyboardInterrupt:
            bar.write(
                f"lgp30 campaign: {len(results)} of {len(tasks)} runs stored in {args.out}; "
                "the same command resumes",
                file=sys.stderr,
            )
            raise
    ordered = [results[t.key] for t in tasks if t.key in results]
    by_name = {t.key: t.name for t in tasks}
    rows = table.scenario_rows(ordered, Counter(by_name[k] for k in failures))
    comparisons = table.comparisons(ordered)
    files = write_outputs(args.out, rows, comparisons)
    out = {
        "campaign": {
            "out": str(args.out),
            "runs_total": len(tasks),
            "runs_stored_before": len(tasks) - len(todo),
            "runs_run": len(todo) - len(failures),
            "runs_failed": len(failures),
            "executor": "dask" if args.dask else "processes",
            "workers": None if args.dask else workers,
            "wall_s": round(time.perf_counter() - started, 3),
            "settings": settings.as_dict(),
        },
        "scenarios": rows,
        "comparisons": comparisons,
        "failures": [{"run": k, "error": v} for k, v in failures.items()],
        "files": files,
    }
    store.write_atomic(args.out / "campaign.json", json.dumps(out, indent=2, sort_keys=True) + "\n")
    print(json.dumps(out, sort_keys=True) if args.json else format_result(out), flush=True)
    return 1 if failures else 0


@contextmanager
def _signals_interrupt() -> Iterator[None]:
    """SIGINT and SIGTERM end the campaign as Ctrl-C does (the runs under way stopped, the stored
    ones kept), even where the shell started it with SIGINT ignored (a background job)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def write_outputs(root: Path, rows: list[dict], comparisons: list[dict]) -> dict[str, str]:
    """The table as CSV and Parquet and the two figures (each through a temporary file).

    Parameters
    ----------
    root : pathlib.Path
        The campaign directory.
    rows : list of dict
        The table's rows, one per scenario.
    comparisons : list of dict
        The comparisons of conditions (runs needed to show each difference).

    Returns
    -------
    dict of str to str
        Path of each file by its name, ``campaign.json`` included (written by the caller).
    """
    from daq.campaign import figures, store, table

    files = {
        name: root / name
        for name in ("campaign.csv", "campaign.parquet", "force-deflation.png", "force-speed.png")
    }
    store.write_atomic(files["campaign.csv"], table.to_csv(rows))
    writers = {
        "campaign.parquet": lambda p: table.write_parquet(rows, p),
        "force-deflation.png": lambda p: figures.save(figures.deflation_figure(rows), p),
        "force-speed.png": lambda p: figures.save(figures.speed_figure(rows), p),
    }
    for name, write in writers.items():
        tmp = files[name].with_name(f".{name}.tmp")
        write(tmp)
        os.replace(tmp, files[name])
    files["campaign.json"] = root / "campaign.json"
    return {k: str(v) for k, v in files.items()}


def _ci(row: dict, key: str, digits: int) -> str:
    mean, low, high = (row[f"{key}_{s}"] for s in ("mean", "ci_low", "ci_high"))
    if mean is None:
        return "n/a"
    return f"{mean:.{digits}f}" if low is None else f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def format_result(out: dict) -> str:
    """The table and the comparisons as text.

    Parameters
    ----------
    out : dict
        The campaign's result, as written to ``campaign.json``.

    Returns
    -------
    str
        The text, lines without a final newline.
    """
    lines = ["scenario              runs  force kN (95 % CI)          slip % (95 % CI)         stand rate"]
    for r in out["scenarios"]:
        lines.append(
            f"{r['scenario']:<20}  {r['runs']:>4}  {_ci(r, 'force_kn', 3):<26}  {_ci(r, 'slip_pct', 2):<23}  "
            f"{r['stand_rate']:.2f}"
        )
    if out["comparisons"]:
        lines += ["", "runs per condition to show the difference at 95 % confidence, 80 % power:"]
    for c in out["comparisons"]:
        need = c["runs_needed_per_condition"]
        diff = "n/a" if c["difference_kn"] is None else f"{c['difference_kn']:+.3f} kN"
        sd = "n/a" if c["pooled_sd_kn"] is None else f"{c['pooled_sd_kn']:.3f} kN"
        lines.append(
            f"  {c['comparison']:<34} difference {diff} ({c['difference_source']}), sd {sd}: "
            f"{'n/a' if need is None else need}"
        )
    failed = out["failures"]
    lines += [f"failed: {f['run']}: {f['error']}" for f in failed]
    c = out["campaign"]
    lines.append(
        f"\n{c['runs_total']} runs ({c['runs_stored_before']} resumed, {c['runs_failed']} failed) "
        f"in {c['wall_s']} s; files in {c['out']}"
    )
    return "\n".join(lines)
