"""The identification study: check mode over seeds, and every shipped recording against Table 1.

``.venv/bin/python -m bench.identification [--seeds N] [--distance M] [--jobs J] [--write-doc]``
runs ``lgp30 run --scenario bench/identification-check.toml --seed S`` (the plant's traction is the
papers' model with known soil) for S = 1..N, and reports, per identified quantity, how often the
95 % interval covers the plant's value and the median relative error (targets: >= 90 %, <= 5 %).
It also analyses ``recordings/*.mcap`` and puts their identified quantities beside the same
quantities from the survey's Table 1 means, and tabulates the soil Jacobian's singular values.
``--write-doc`` replaces the tables between the markers of ``docs/identification.md``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from daq.analyze import analyze, frames_of, recorded_setup
from daq.comparison import ModelComparison, SiteSetup
from model.identify import IDENTIFIED, NOT_IDENTIFIABLE, lumped_soil, soil_jacobian
from model.parameters import terrain_statistics

ROOT = Path(__file__).parents[1]
CHECK_SCENARIO = Path(__file__).with_name("identification-check.toml")
DOC = ROOT / "docs" / "identification.md"
COVERAGE_TARGET, ERROR_TARGET = 0.90, 0.05


def check_run(seed: int, distance_m: float) -> dict:
    """One check-mode run's summary (``lgp30 run --json``)."""
    cmd = [sys.executable, "-m", "daq", "run", "--scenario", str(CHECK_SCENARIO), "--seed", str(seed)]
    cmd += ["--distance", str(distance_m), "--no-record", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=1200)
    return json.loads(out.stdout)


def study(seeds: list[int], distance_m: float, jobs: int = 1) -> dict:
    """Coverage and median relative error of each identified quantity over check-mode runs."""
    with ThreadPoolExecutor(jobs) as pool:
        runs = list(pool.map(lambda s: check_run(s, distance_m), seeds))
    rows, per_run = {}, []
    for seed, run in zip(seeds, runs, strict=True):
        truth, params = run["truth"]["soil"], run["identified"]["parameters"]
        entry = {"seed": seed, "windows": run["identified"]["windows_used"], "slip_mean": run["slip_mean"]}
        for name in IDENTIFIED:
            p = params.get(name)
            entry[name] = None if p is None else (p["value"], *p["ci95"], truth[name])
        per_run.append(entry)
    for name in IDENTIFIED:
        got = [e[name] for e in per_run if e[name] is not None]
        covered = [lo <= t <= hi for _, lo, hi, t in got]
        errors = [abs(v / t - 1) for v, _, _, t in got]
        rows[name] = {
            "runs": len(seeds),
            "identified": len(got),
            "coverage": sum(covered) / len(seeds),
            "median_rel_error": float(np.median(errors)) if errors else float("nan"),
            "truth": got[0][3] if got else float("nan"),
        }
    return {"quantities": rows, "runs": per_run, "distance_m": distance_m}


def recordings_table() -> list[dict]:
    """Identified quantities of every shipped recording beside those of the Table 1 means."""
    out = []
    for path in sorted((ROOT / "recordings").glob("*.mcap")):
        frames, reader = frames_of(path)
        calibration, site = recorded_setup(reader)
        summary = analyze(frames, calibration, site).summary
        comparison = ModelComparison(site)
        table1 = lumped_soil(terrain_statistics(site.condition).mean, comparison.contact, comparison.reading)
        out.append(
            {
                "recording": path.name,
                "identified": summary["identified"],
                "adequacy": summary["adequacy"],
                "table1": dict(zip(IDENTIFIED, (float(v) for v in table1), strict=True)),
            }
        )
    return out


def jacobian_table() -> list[dict]:
    """Singular values of d ln F / d ln (k_p, m_m, c, phi, K_w) over 5-25 % slip at Table 1 means."""
    out = []
    for condition in ("undrained", "drained"):
        for load_n in (26e3, 34.5e3):
            site = SiteSetup(load_n, 0.15, condition, 2009, 200.0)
            contact = ModelComparison(site).contact
            _, sv = soil_jacobian(np.linspace(0.05, 0.25, 21), terrain_statistics(condition).mean, contact)
            out.append({"condition": condition, "load_kn": load_n / 1e3, "singular_values": sv.tolist()})
    return out


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def markdown(result: dict, recordings: list[dict], jacobian: list[dict], command: str) -> dict[str, str]:
    """The three tables of ``docs/identification.md``, by marker name."""
    jac = [
        "| terrain | load | singular values (k_p, m_m, c, phi, K_w directions) | rank |",
        "|---|---|---|---|",
    ]
    for row in jacobian:
        sv = row["singular_values"]
        rank = sum(s > 1e-6 * sv[0] for s in sv)
        jac.append(
            f"| {row['condition']} | {row['load_kn']:g} kN | {', '.join(f'{s:.2e}' for s in sv)} | {rank} |"
        )
    q = result["quantities"]
    study_rows = [
        f"`{command}` ({len(result['runs'])} seeds, {result['distance_m']:g} m each):",
        "",
        "| quantity | plant's value | identified in | 95 % CI covers it | target "
        "| median relative error | target |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in q.items():
        study_rows.append(
            f"| {name} | {_fmt(r['truth'])} | {r['identified']}/{r['runs']} runs "
            f"| {100 * r['coverage']:.0f} % "
            f"| >= 90 % ({'met' if r['coverage'] >= COVERAGE_TARGET else '**not met**'}) "
            f"| {100 * r['median_rel_error']:.2f} % "
            f"| <= 5 % ({'met' if r['median_rel_error'] <= ERROR_TARGET else '**not met**'}) |"
        )
    study_rows += [
        "",
        "| seed | windows | mean slip | " + " | ".join(f"{n} (95 % CI)" for n in IDENTIFIED) + " |",
    ]
    study_rows.append("|---|---|---|" + "---|" * len(IDENTIFIED))
    for e in result["runs"]:
        cells = [
            "not identified" if e[n] is None else f"{_fmt(e[n][0])} ({_fmt(e[n][1])}-{_fmt(e[n][2])})"
            for n in IDENTIFIED
        ]
        study_rows.append(
            f"| {e['seed']} | {e['windows']} | {100 * e['slip_mean']:.2f} % | " + " | ".join(cells) + " |"
        )
    rec = [
        "| recording | windows | T identified (95 % CI) | T from Table 1 | i_K identified (95 % CI) "
        "| i_K from Table 1 | variability survey / fitted | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in recordings:
        p = r["identified"]["parameters"]
        cells = []
        for name in IDENTIFIED:
            got = p.get(name)
            cells.append(
                "not identified"
                if got is None
                else f"{_fmt(got['value'])} ({_fmt(got['ci95'][0])}-{_fmt(got['ci95'][1])})"
            )
            cells.append(_fmt(r["table1"][name]))
        a = r["adequacy"]
        rec.append(
            f"| {r['recording']} | {r['identified']['windows_used']} | "
            + " | ".join(cells)
            + f" | {a['variability_pct_survey']} / {a['variability_pct_fitted']} % | {a['statement']} |"
        )
    rec.append("")
    rec.append(f"Not identifiable from any of them: {', '.join(NOT_IDENTIFIABLE)} (separately).")
    return {"jacobian": "\n".join(jac), "study": "\n".join(study_rows), "recordings": "\n".join(rec)}


def write_doc(tables: dict[str, str], doc: Path = DOC) -> None:
    """Replace each ``<!-- identification:NAME:begin/end -->`` block of ``doc`` by its table."""
    text = doc.read_text(encoding="utf-8")
    for name, table in tables.items():
        begin, end = f"<!-- identification:{name}:begin -->", f"<!-- identification:{name}:end -->"
        head, _, rest = text.partition(begin)
        _, _, tail = rest.partition(end)
        text = f"{head}{begin}\n{table}\n{end}{tail}"
    doc.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m bench.identification", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--seeds", type=int, default=20, help="check-mode runs, seeds 1..N (default 20)")
    parser.add_argument("--distance", type=float, default=100.0, help="path length of each run [m]")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    parser.add_argument(
        "--write-doc", action="store_true", help="write the tables into docs/identification.md"
    )
    args = parser.parse_args(argv)
    command = f"python -m bench.identification --seeds {args.seeds} --distance {args.distance:g}"
    result = study(list(range(1, args.seeds + 1)), args.distance, args.jobs)
    tables = markdown(result, recordings_table(), jacobian_table(), command)
    for table in tables.values():
        print(table, end="\n\n")
    if args.write_doc:
        write_doc(tables)
    ok = all(
        r["coverage"] >= COVERAGE_TARGET and r["median_rel_error"] <= ERROR_TARGET
        for r in result["quantities"].values()
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
