"""``lgp30 model``: the papers' simulation table (P2 Sect 3.1) and the validation against the papers."""

from __future__ import annotations

import argparse
import json
from collections import Counter

from daq.cli._args import CRITICAL_SINKAGE_M, DEFLECTION_M, PATCHES, SLIP, WIDTH_M, integer, number
from daq.outputs import claim, write_atomic
from model.errors import ParameterError
from model.parameters import TERRAIN_CONDITIONS
from model.predict import check_slip, model_constants
from model.reading import OPTIONS, Reading
from model.scenario import LOAD_KN, SEED
from model.simulation import mean_case, path_case, spread

NAME = "model"
HELP = "print the papers' model for both loads x both terrains, or write docs/validation.md"
WRITES_FILES = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options: loads, terrains, geometry, slips, path seed, output form, and every Reading option.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument(
        "--load-kn", type=number(LOAD_KN), action="append", help="vehicle load [kN], repeatable (26, 34.5)"
    )
    parser.add_argument(
        "--terrain", action="append", help=f"terrain condition, repeatable ({', '.join(TERRAIN_CONDITIONS)})"
    )
    parser.add_argument(
        "--deflection-m",
        type=number(DEFLECTION_M),
        default=model_constants()["contact"]["deflection_m"],
        help="tyre deflection delta [m] (default %(default)s)",
    )
    parser.add_argument(
        "--width-m", type=number(WIDTH_M), help="contact width B [m] (default: the tyre's 0.429 m)"
    )
    parser.add_argument(
        "--slip",
        type=number(SLIP),
        nargs="+",
        default=[0.2, 0.3, 0.4],
        help="slips for the tractive force, fractions in (0, 1] (default 0.2 0.3 0.4)",
    )
    parser.add_argument(
        "--seed", type=integer(SEED), default=2009, help="seed of the 15-station path (default 2009)"
    )
    parser.add_argument(
        "--distribution", default="lognormal", help="station distribution (lognormal, truncnormal)"
    )
    parser.add_argument("--json", action="store_true", help="print the cases as JSON")
    parser.add_argument(
        "--validate",
        action="store_true",
        help="write the validation table against the papers (with the reading, deflection and seed given)",
    )
    parser.add_argument(
        "-o", "--output", default="docs/validation.md", help="file for --validate (default %(default)s)"
    )
    group = parser.add_argument_group("reading options (docs/model.md)")
    for name, allowed in OPTIONS.items():
        group.add_argument(
            f"--{name.replace('_', '-')}",
            dest=name,
            default=allowed[0],
            help=f"{' | '.join(allowed)} (default {allowed[0]})",
        )
    group.add_argument(
        "--n-share",
        type=integer(PATCHES),
        default=Reading.n_share,
        help="patches sharing the load (default 4)",
    )
    group.add_argument(
        "--n-ruts", type=integer(PATCHES), default=Reading.n_ruts, help="ruts in Eqs 32-34 (default 2)"
    )
    group.add_argument(
        "--critical-sinkage-m",
        type=number(CRITICAL_SINKAGE_M),
        default=Reading.critical_sinkage_m,
        help="critical sinkage for Eq 1's terrain pressure [m] (default 0.10)",
    )


def reading_from(args: argparse.Namespace) -> Reading:
    """The Reading the options ask for (ParameterError on a bad value).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    model.reading.Reading
        The reading: its options, ``n_share``, ``n_ruts`` and ``critical_sinkage_m``.
    """
    return Reading(
        **{name: getattr(args, name) for name in OPTIONS},
        n_share=args.n_share,
        n_ruts=args.n_ruts,
        critical_sinkage_m=args.critical_sinkage_m,
    )


def cases(args: argparse.Namespace) -> list[dict]:
    """Every mean-terrain and path case the options ask for.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    list of dict
        The mean-terrain cases, then the path cases, each per terrain and load.

    Raises
    ------
    model.errors.ParameterError
        For a load not > 0 kN, or a slip outside (0, 1].
    """
    reading = reading_from(args)
    loads_kn = args.load_kn or [26.0, 34.5]
    terrains = args.terrain or list(TERRAIN_CONDITIONS)
    slips = check_slip(args.slip).tolist()
    for load_kn in loads_kn:
        if not load_kn > 0:
            raise ParameterError(f"load-kn: must be > 0 kN, got {load_kn}")
    out = []
    for kind in ("mean", "path"):
        for condition in terrains:
            for load_kn in loads_kn:
                common = (load_kn * 1e3, condition, args.deflection_m, args.width_m, slips, reading)
                if kind == "mean":
                    out.append(mean_case(*common))
                else:
                    out.append(path_case(*common, seed=args.seed, distribution=args.distribution))
    return out


def _fmt(v: float, scale: float = 1.0, digits: int = 3) -> str:
    return f"{v * scale:.{digits}f}"


def _mean_row(case: dict) -> str:
    r, w = case["results"], case["inputs"]["contact"]["load_n"]
    forces = " ".join(
        f"{f / 1e3:6.2f} ({p:5.1f})"
        for f, p in zip(r["tractive_force_n"].values(), r["tractive_force_pct_weight"].values(), strict=True)
    )
    verdicts = "/".join(r["verdict"].values())
    return (
        f"{case['inputs']['terrain_condition']:<9} {w / 1e3:5.1f} "
        f"{_fmt(r['contact_pressure_pa'], 1e-3, 1):>6} "
        f"{_fmt(r['terrain_pressure_pa'], 1e-3, 1):>6} {r['sinkage_m']:.3f} {r['kinematic_slip']:.3f}  "
        f"{forces}  "
        f"{r['compaction_n'] / 1e3:5.2f} {r['bulldozing_n'] / 1e3:5.2f} {r['tyre_deformation_n'] / 1e3:5.2f} "
        f"{r['total_resistance_n'] / 1e3:5.2f}  {verdicts}"
    )


def _path_row(case: dict) -> str:
    r, w = case["results"], case["inputs"]["contact"]["load_n"]

    def mmm(values, scale=1.0, digits=3) -> str:
        s = spread(values)
        return "/".join(f"{s[k] * scale:.{digits}f}" for k in ("min", "median", "max"))

    forces = " ".join(mmm(p, 1.0, 1) for p in r["tractive_force_pct_weight"].values())
    counts = Counter(v for vs in r["verdict"].values() for v in vs)
    verdicts = ", ".join(f"{k} {counts[k]}" for k in ("mobile", "at_risk", "immobile") if counts[k])
    return (
        f"{case['inputs']['terrain_condition']:<9} {w / 1e3:5.1f}  {mmm(r['sinkage_m'])}  "
        f"{mmm(r['kinematic_slip'])}  {forces}  {mmm(r['total_resistance_n'], 1e-3, 2)}  {verdicts}"
    )


def text_report(all_cases: list[dict]) -> str:
    """The simulation table (mean terrain) and the path table (min/median/max over the stations).

    Parameters
    ----------
    all_cases : list of dict
        The cases of :func:`cases`.

    Returns
    -------
    str
        The tables as text (P2 Sect 3.1), with their units and notes.
    """
    first = all_cases[0]["inputs"]
    slips = "/".join(f"{100 * s:g}" for s in first["slip"])
    reading = ", ".join(f"{k}={v}" for k, v in first["reading"].items())
    c = first["contact"]
    lines = [
        f"LGP-30 on Sepang peat, P2 Sect 3.1 (reading: {reading})",
        f"tyre B = {c['B_m']} m, D = {c['D_m']} m, delta = {c['delta_m']} m, H = {c['H_m']:.4f} m, "
        f"D_h = {c['D_h_m']:.4f} m, {c['n_patches']} patches",
        "",
        "Mean Table 1 terrain",
        f"terrain   W kN  P_vc  p_g(zc)  z0 m  i_rd   F kN (%W) at {slips} % slip   "
        "R_c   R_b   R_h   R_tot kN  verdict per slip",
    ]
    lines += [_mean_row(k) for k in all_cases if k["kind"] == "mean"]
    paths = [k for k in all_cases if k["kind"] == "path"]
    if paths:
        p = paths[0]["inputs"]
        lines += [
            "",
            f"Along the path: {len(p['station_x_m'])} stations, seed {p['seed']}, {p['distribution']} "
            "(min/median/max)",
            f"terrain   W kN  z0 m               i_rd               F %W at {slips} % slip        "
            "R_tot kN     verdicts (station x slip)",
        ]
        lines += [_path_row(k) for k in paths]
    lines += ["", "P_vc, p_g(zc) in kPa; p_g(zc) = Eq 1 at the critical sinkage; verdict rule: docs/model.md"]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Print the tables (or JSON), or write the validation file.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    model.errors.ParameterError
        For a bad option, or ``--width-m`` with ``--validate``.
    """
    if args.validate:
        if args.width_m is not None:
            raise ParameterError(
                f"width-m: --validate uses the tyre's nominal width (and the papers' +35 %), "
                f"got {args.width_m}"
            )
        reading = reading_from(args)
        output = claim(args.output, force=args.force)  # before the minutes of work, not after
        from model.validation import validation_markdown  # scipy.optimize: imported only when asked

        text = validation_markdown(seed=args.seed, deflection_m=args.deflection_m, reading=reading)
        write_atomic(output, text.encode("utf-8"), force=args.force)
        print(f"wrote {args.output}")
        return 0
    all_cases = cases(args)
    print(json.dumps({"cases": all_cases}, indent=1) if args.json else text_report(all_cases))
    return 0
