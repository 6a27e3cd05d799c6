"""Run the papers' test matrix through the plant and print the calibration table (docs/plant.md).

``python -m model.plant.calibration [--seeds N] [SCENARIO ...]``: for each scenario the mean gross
tractive force and slip while mobile (not stuck, moving faster than ``MOBILE_FRACTION`` of the target
speed, i.e. excluding starting and stopping as P1 does), the number of stuck events, the time stuck,
the distance reached and the run time, averaged over seeds ``seed .. seed + N - 1``. The driver reads
an ideal display: the true speed, refreshed every ``DISPLAY_PERIOD_NS`` (the K3GN's 100 ms).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace

from model.constants import NS_PER_S
from model.plant.config import PlantSpec
from model.plant.field_run import FieldRun
from model.scenario import Scenario, list_scenarios, load_scenario

DISPLAY_PERIOD_NS = 100_000_000
MOBILE_FRACTION = 0.5


@dataclass(frozen=True)
class RunSummary:
    """What one run did.

    Parameters
    ----------
    tractive_force_n : float
        Mean gross tractive force while mobile [N].
    slip : float
        Mean slip while mobile [-].
    stuck_events : int
        Number of stuck events.
    stuck_s : float
        Time stuck [s].
    distance_m : float
        Distance reached [m].
    duration_s : float
        Simulated duration [s].
    """

    tractive_force_n: float
    slip: float
    stuck_events: int
    stuck_s: float
    distance_m: float
    duration_s: float


def simulate(scenario: Scenario, spec: PlantSpec | None = None) -> RunSummary:
    """Drive one run to its end with an ideal 100 ms display and summarise it.

    Parameters
    ----------
    scenario : Scenario
        The run.
    spec : PlantSpec, optional
        The plant's constants; default ``plant.toml``.

    Returns
    -------
    RunSummary
        Means while mobile (NaN if never mobile), stuck events and times.
    """
    run = FieldRun(scenario, spec)
    display: float | None = None
    force_sum = slip_sum = 0.0
    mobile = 0
    mobile_speed = MOBILE_FRACTION * scenario.target_speed_mps
    truth = None
    while not run.done:
        if run.t_ns % DISPLAY_PERIOD_NS == 0:
            display = run.speed_mps * 3.6
        truth = run.step(run.driver.command(run.t_ns, display))
        if not truth.stuck and truth.speed_true_mps > mobile_speed and not math.isnan(truth.slip):
            force_sum += truth.tractive_force_n
            slip_sum += truth.slip
            mobile += 1
    assert truth is not None
    stuck_events = sum(1 for _, kind, _ in run.events if kind == "stuck")
    return RunSummary(
        tractive_force_n=force_sum / mobile if mobile else math.nan,
        slip=slip_sum / mobile if mobile else math.nan,
        stuck_events=stuck_events,
        stuck_s=run.stuck_time_ns / NS_PER_S,
        distance_m=truth.position_m,
        duration_s=truth.t_ns / NS_PER_S,
    )


def matrix_row(scenario: Scenario, n_seeds: int) -> list[RunSummary]:
    """Summaries of ``scenario`` for seeds ``scenario.seed + k``, k < n_seeds.

    Parameters
    ----------
    scenario : Scenario
        The run to repeat.
    n_seeds : int
        Number of seeds.

    Returns
    -------
    list of RunSummary
        One summary per seed.
    """
    return [simulate(replace(scenario, seed=scenario.seed + k)) for k in range(n_seeds)]


def _mean(values: list[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return sum(finite) / len(finite) if finite else math.nan


def main(argv: list[str] | None = None) -> int:
    """Print the calibration table of the scenarios given on the command line.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status, 0.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="scenario names (default: the undrained matrix)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per scenario (default 3)")
    args = parser.parse_args(argv)
    names = args.scenarios or [n for n in list_scenarios() if not n.endswith("-drained")]
    print(f"seeds per scenario: {args.seeds}")
    print("| scenario | F mobile kN | slip mobile | stuck events | time stuck s | reached m | run s |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        rows = matrix_row(load_scenario(name), args.seeds)
        cells = (
            _mean([r.tractive_force_n for r in rows]) / 1e3,
            _mean([r.slip for r in rows]),
            _mean([r.stuck_events for r in rows]),
            _mean([r.stuck_s for r in rows]),
            _mean([r.distance_m for r in rows]),
            _mean([r.duration_s for r in rows]),
        )
        print("| {} | {:.2f} | {:.2f} | {:.1f} | {:.0f} | {:.0f} | {:.0f} |".format(name, *cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
