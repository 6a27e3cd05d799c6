"""Running a campaign's tasks: one run in a worker, on local processes or on a Dask cluster.

Each run goes through :func:`daq.cli.run.run_chain` with the options ``lgp30 run --scenario X
--seed N --no-record`` would parse, so its summary is the one that command prints. Results come
back as they finish and are handed to ``on_result`` (which stores them) in the calling process.
A run that raises is returned as a failure with a one-line reason, never raised.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from daq.campaign.plan import Settings, Task
from model.errors import Lgp30Error, ParameterError


class CampaignError(Lgp30Error):
    """The campaign cannot go on (its stored runs are kept); exit status 1."""

    exit_code = 1


#: set in each local worker process by the pool's initializer: the campaign's stop flag
_stop: threading.Event | None = None


def run_arguments(task: Task, settings: Settings, record_dir: Path | None) -> list[str]:
    """The ``lgp30 run`` options of one task.

    Parameters
    ----------
    task : daq.campaign.plan.Task
        The run.
    settings : daq.campaign.plan.Settings
        What every run of the campaign shares.
    record_dir : pathlib.Path or None
        Directory of the run's recording ``<key>.mcap``; None for ``--no-record``.

    Returns
    -------
    list of str
        The command-line words.
    """
    argv = ["--scenario", task.scenario, "--seed", str(task.seed), "--protocol", settings.protocol]
    if settings.distance_m is not None:
        argv += ["--distance", repr(settings.distance_m)]
    if settings.calibration is not None:
        argv += ["--calibration", settings.calibration]
    argv += ["--no-record"] if record_dir is None else ["--record", str(record_dir / f"{task.key}.mcap")]
    return argv


def run_task(task: Task, settings: Settings, record_dir: Path | None) -> dict:
    """One run of the whole chain.

    Parameters
    ----------
    task : daq.campaign.plan.Task
        The run.
    settings : daq.campaign.plan.Settings
        What every run of the campaign shares.
    record_dir : pathlib.Path or None
        Directory of the run's recording; None records nothing.

    Returns
    -------
    dict
        The result to store, or ``{"key", "error"}`` if it failed.
    """
    from daq.cli import run as run_command

    parser = argparse.ArgumentParser(prog="lgp30 run")
    run_command.add_arguments(parser)
    args = parser.parse_args(run_arguments(task, settings, record_dir))
    stop = _stop if _stop is not None else threading.Event()
    started, cpu = time.perf_counter(), time.process_time()
    try:
        summary, _ = run_command.run_chain(args, stop=stop)
    except Exception as exc:  # one failed run is reported, not fatal
        text = str(exc).splitlines()[0] if str(exc) else ""
        return {"key": task.key, "error": f"{type(exc).__name__}: {text}"}
    if stop.is_set():
        return {"key": task.key, "error": "interrupted"}
    return {
        "key": task.key,
        "seed": task.seed,
        "conditions": task.conditions(),
        "settings": settings.as_dict(),
        "summary": summary,
        "wall_s": round(time.perf_counter() - started, 3),
        "cpu_s": round(time.process_time() - cpu, 3),
    }


def _init_worker(stop: threading.Event) -> None:
    """In each worker: Ctrl-C is the parent's to handle; it sets ``stop``, which ends the runs.
    SIGTERM ends a worker at once (the parent then reports a broken pool)."""
    global _stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _stop = stop


def default_workers() -> int:
    """All the cores this process may run on.

    Returns
    -------
    int
        The number of cores.
    """
    return len(os.sched_getaffinity(0))


def run_local(
    tasks: Iterable[Task],
    settings: Settings,
    record_dir: Path | None,
    on_result: Callable[[dict], None],
    workers: int,
) -> None:
    """Run ``tasks`` on ``workers`` processes; Ctrl-C stops the runs under way and raises.

    Parameters
    ----------
    tasks : iterable of daq.campaign.plan.Task
        The runs.
    settings : daq.campaign.plan.Settings
        What every run of the campaign shares.
    record_dir : pathlib.Path or None
        Directory of the runs' recordings; None records nothing.
    on_result : callable
        Called in this process with each run's result as it finishes.
    workers : int
        Worker processes.

    Raises
    ------
    CampaignError
        When a worker process dies.
    """
    stop = multiprocessing.get_context().Event()
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(stop,)) as pool:
        pending: set[Future] = {pool.submit(run_task, t, settings, record_dir) for t in tasks}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    on_result(future.result())
        except BrokenProcessPool:
            stop.set()
            raise CampaignError(
                "a worker process died (killed, or out of memory); the runs stored so far are kept "
                "and the same command resumes"
            ) from None
        except BaseException:
            stop.set()
            for future in pending:
                future.cancel()
            raise


def run_dask(
    tasks: Iterable[Task],
    settings: Settings,
    record_dir: Path | None,
    on_result: Callable[[dict], None],
    address: str,
) -> None:
    """Run ``tasks`` on the Dask distributed cluster at ``address`` (``pip install lgp30-daq[dask]``).

    Parameters
    ----------
    tasks : iterable of daq.campaign.plan.Task
        The runs.
    settings : daq.campaign.plan.Settings
        What every run of the campaign shares.
    record_dir : pathlib.Path or None
        Directory of the runs' recordings; None records nothing.
    on_result : callable
        Called in this process with each run's result as it finishes.
    address : str
        The scheduler's address.

    Raises
    ------
    model.errors.ParameterError
        Without dask's distributed, or when the scheduler cannot be reached.
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ParameterError("--dask: needs dask's distributed (pip install 'lgp30-daq[dask]')") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError(f"--dask: cannot reach the scheduler at {address!r} ({exc})") from None
    with client:
        futures = [client.submit(run_task, t, settings, record_dir, pure=False) for t in tasks]
        try:
            for future in as_completed(futures):
                on_result(future.result())
        except BaseException:
            client.cancel(futures)
            raise
