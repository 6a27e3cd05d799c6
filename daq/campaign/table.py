"""The campaign table (per scenario) and the papers' comparisons with the runs each one needs.

Per scenario: the runs, the mean and 95 % Student-t interval of the runs' mean tractive force and
mean slip, the stand rate (share of runs with at least one stuck event), the model's most frequent
verdict, and, where the run summaries carry them, ``mobility`` and ``identified`` (numbers
averaged, flags as rates, words as the most frequent). Comparisons: the conference paper's speed
series (P1 Sect 4, field means at 6/10/12 km/h, Tests I and II) with its reported differences, and
the tyre-deflation steps at each load (P2 Sect 3.2, which prints no figure: the campaign's own
difference is used).
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from collections import Counter
from collections.abc import Sequence

from daq.campaign.stats import pooled_sd, runs_needed, t_interval
from model.validation import PAPER_FIELD_KN

#: the travel speeds of PAPER_FIELD_KN's means [km/h] (P1 Sect 4)
FIELD_SPEEDS_KMH = (6.0, 10.0, 12.0)
#: the speed of the deflation series [km/h] (P2 Sect 3.2)
DEFLATION_SPEED_KMH = 12.0
CONFIDENCE = 0.95
ALPHA = 1 - CONFIDENCE
POWER = 0.8
#: summary keys other issues add; summarised when present
OPTIONAL_KEYS = ("mobility", "identified")
CONDITIONS = ("scenario", "load_kn", "inflation_reduction_pct", "target_speed_kmh", "terrain")


def _force_kn(result: dict) -> float:
    v = result["summary"].get("tractive_force_kn_mean")
    return math.nan if v is None else float(v)


def _slip_pct(result: dict) -> float:
    v = result["summary"].get("slip_mean")
    return math.nan if v is None else 100.0 * float(v)


def _flatten(prefix: str, value: object) -> dict[str, object]:
    """``{"a": {"b": 1}}`` as ``{"a.b": 1}``; an absent value, or a list (reasons, names), gives no column."""
    if value is None or isinstance(value, list):
        return {}
    if isinstance(value, dict):
        out: dict[str, object] = {}
        for k, v in value.items():
            out.update(_flatten(f"{prefix}.{k}", v))
        return out
    return {prefix: value}


def _summarise(values: list[object]) -> object:
    """Mean of numbers, rate of flags, most frequent word (None values left out)."""
    values = [v for v in values if v is not None]
    if not values:
        return None
    if all(isinstance(v, bool) for v in values):
        return sum(values) / len(values)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return sum(values) / len(values)
    return Counter(map(str, values)).most_common(1)[0][0]


def _rounded(x: float, digits: int) -> float | None:
    return round(x, digits) if math.isfinite(x) else None


def scenario_rows(results: Sequence[dict], failures: Counter[str]) -> list[dict]:
    """One row per scenario, in the order the results' scenarios first appear.

    Parameters
    ----------
    results : sequence of dict
        The stored runs' results.
    failures : collections.Counter of str
        Failed runs per scenario name.

    Returns
    -------
    list of dict
        The rows (see the module docstring for the columns).
    """
    by_scenario: dict[str, list[dict]] = {}
    for r in results:
        by_scenario.setdefault(r["conditions"]["scenario"], []).append(r)
    rows = []
    for name, runs in by_scenario.items():
        force = t_interval([_force_kn(r) for r in runs], CONFIDENCE)
        slip = t_interval([_slip_pct(r) for r in runs], CONFIDENCE)
        row: dict[str, object] = {k: runs[0]["conditions"][k] for k in CONDITIONS}
        row |= {
            "runs": len(runs),
            "failures": failures.get(name, 0),
            "force_kn_mean": _rounded(force.mean, 4),
            "force_kn_ci_low": _rounded(force.low, 4),
            "force_kn_ci_high": _rounded(force.high, 4),
            "force_kn_sd": _rounded(force.sd, 4),
            "slip_pct_mean": _rounded(slip.mean, 3),
            "slip_pct_ci_low": _rounded(slip.low, 3),
            "slip_pct_ci_high": _rounded(slip.high, 3),
            "slip_pct_sd": _rounded(slip.sd, 3),
            "stand_rate": round(sum(r["summary"]["stuck_events"] > 0 for r in runs) / len(runs), 4),
            "stuck_events_mean": round(sum(r["summary"]["stuck_events"] for r in runs) / len(runs), 3),
        }
        for key in OPTIONAL_KEYS:
            flat = [_flatten(key, r["summary"].get(key)) for r in runs]
            for column in dict.fromkeys(c for f in flat for c in f):
                row[column] = _summarise([f.get(column) for f in flat])
        rows.append(row)
    return rows


def _comparison(what: str, a: list[dict], b: list[dict], paper_kn: float | None) -> dict:
    fa, fb = [_force_kn(r) for r in a], [_force_kn(r) for r in b]
    ia, ib = t_interval(fa), t_interval(fb)
    measured = ia.mean - ib.mean
    difference = measured if paper_kn is None else paper_kn
    sd = pooled_sd(fa, fb)
    return {
        "comparison": what,
        "a": a[0]["conditions"]["scenario"],
        "b": b[0]["conditions"]["scenario"],
        "difference_kn": _rounded(difference, 4),
        "difference_source": "campaign (the paper prints no figure)" if paper_kn is None else "paper",
        "campaign_difference_kn": _rounded(measured, 4),
        "pooled_sd_kn": _rounded(sd, 4),
        "runs_a": ia.n,
        "runs_b": ib.n,
        "runs_needed_per_condition": runs_needed(difference, sd, ALPHA, POWER),
    }


def comparisons(results: Sequence[dict]) -> list[dict]:
    """The papers' comparisons the campaign's scenarios allow.

    Each comes with the runs per condition needed to show its difference at 95 % confidence and 80 %
    power given the measured scatter.

    Parameters
    ----------
    results : sequence of dict
        The stored runs' results.

    Returns
    -------
    list of dict
        One row per comparison.

    References
    ----------
    P1 Sect 4 (speed series, Tests I and II); P2 Sect 3.2 (tyre deflation).
    """
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        c = r["conditions"]
        key = (c["load_kn"], c["inflation_reduction_pct"], c["target_speed_kmh"], c["terrain"])
        groups.setdefault(key, []).append(r)
    out = []
    series = {(load, infl, terrain) for load, infl, _, terrain in groups}
    for load, infl, terrain in sorted(series):
        speeds = {s: groups.get((load, infl, s, terrain)) for s in FIELD_SPEEDS_KMH}
        for (i, si), (j, sj) in itertools.combinations(enumerate(FIELD_SPEEDS_KMH), 2):
            if speeds[si] and speeds[sj]:
                for test, field in PAPER_FIELD_KN.items():
                    what = f"speed {si:g} vs {sj:g} km/h, {test}"
                    out.append(_comparison(what, speeds[si], speeds[sj], field[i] - field[j]))
    loads = {(load, terrain) for load, _, speed, terrain in groups if speed == DEFLATION_SPEED_KMH}
    for load, terrain in sorted(loads):
        steps = sorted(i for ld, i, s, t in groups if (ld, s, t) == (load, DEFLATION_SPEED_KMH, terrain))
        base = groups[(load, steps[0], DEFLATION_SPEED_KMH, terrain)]
        for infl in steps[1:]:
            what = f"deflation {infl:g} vs {steps[0]:g} %, {load:g} kN"
            out.append(_comparison(what, groups[(load, infl, DEFLATION_SPEED_KMH, terrain)], base, None))
    return out


def to_csv(rows: Sequence[dict]) -> str:
    """The rows as CSV.

    Parameters
    ----------
    rows : sequence of dict
        The rows (columns: the union of the rows' keys, in first-seen order; no rows, no columns).

    Returns
    -------
    str
        The CSV text, with its header line.
    """
    columns = list(dict.fromkeys(k for r in rows for k in r))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def write_parquet(rows: Sequence[dict], path: str) -> None:
    """The rows as a Parquet file (pyarrow), written as a whole.

    Parameters
    ----------
    rows : sequence of dict
        The rows (columns: the union of the rows' keys, in first-seen order).
    path : str
        The Parquet file.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    pq.write_table(table, path)
