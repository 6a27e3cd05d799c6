"""Run the benchmark suite and print its table: ``.venv/bin/python -m bench [--quick] [--write-readme]``.

Each benchmark is a module ``bench/bench_<name>.py`` with ``run(quick) -> dict``; this runner calls
them in turn (``--only P1,P3`` picks some), prints one table of figures, targets and ratios, and with
``--write-readme`` puts the table, the command and the machine into ``bench/README.md`` between its
markers. ``--json FILE`` keeps every figure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from bench import (
    bench_analyze,
    bench_campaign,
    bench_emulator,
    bench_live,
    bench_model,
    bench_replay,
    bench_startup,
)
from bench.measure import machine

#: the files whose table (between the markers) ``--write-readme`` replaces
READMES = (Path(__file__).with_name("README.md"), Path(__file__).parents[1] / "README.md")
BEGIN, END = "<!-- bench:table:begin -->", "<!-- bench:table:end -->"

Row = tuple[str, str, str, str, bool | None]  # id, what, measured, target, met


def _p1(r: dict) -> list[Row]:
    return [
        (
            "P1",
            f"`lgp30 analyze` in-process, {r['frames'] / 1e6:.2f} M frames",
            f"{r['analyze_frames_per_s'] / 1e6:.2f} M frames/s wall "
            f"({r['analyze_frames_per_cpu_s'] / 1e6:.2f} M/s CPU)",
            ">= 2 M frames/s",
            r["analyze_frames_per_s"] >= 2e6,
        ),
        (
            "P1",
            f"vs naive loop (mcap iter + can.Message + cantools), {r['naive_frames'] // 1000} k frames",
            f"{r['naive_frames_per_s'] / 1e3:.1f} k frames/s: **{r['speedup']:.0f}x** "
            f"({r['speedup_cpu']:.0f}x CPU)",
            ">= 50x",
            r["speedup"] >= 50,
        ),
        (
            "P1",
            f"peak RSS `lgp30 analyze`, 1 M vs {r['big_frames'] / 1e6:.0f} M frames",
            f"{r['rss_small_mib']:.0f} MiB vs {r['rss_big_mib']:.0f} MiB",
            "flat",
            r["rss_big_mib"] <= 1.2 * r["rss_small_mib"],
        ),
        (
            "P1",
            f"`lgp30 analyze` command, {r['big_frames'] / 1e6:.0f} M frames "
            f"(start-up {r['cli_start_up_s']:.1f} s)",
            f"{r['cli_big_wall_s']:.1f} s: {r['cli_big_frames_per_s'] / 1e6:.2f} M frames/s incl. start-up",
            "",
            None,
        ),
    ]


def _p2(r: dict) -> list[Row]:
    rows: list[Row] = [
        (
            "P2",
            "live logger (MCAP + Rerun save) alone, from the virtual bus",
            f"{r['alone_frames_per_s'] / 1e3:.0f} k frames/s, lost {r['lost']}, "
            f"overflow {r['queue_overflow']}",
            ">= 50 k frames/s, 0 lost",
            r["alone_frames_per_s"] >= 50e3 and r["lost"] == 0 and r["all_received"],
        ),
        (
            "P2",
            "live logger with the sender in the same process (one GIL)",
            f"{r['concurrent_frames_per_s'] / 1e3:.0f} k frames/s, lost {r['lost']}",
            "(>= 50 k frames/s)",
            r["concurrent_frames_per_s"] >= 50e3 and r["lost"] == 0,
        ),
    ]
    for rate in bench_live.LATENCY_RATES:
        p = r[f"paced_{rate}"]
        runs = len(p["windows"])
        each = f" (median of {runs} runs; p99 {', '.join(f'{v:.1f}' for v in p['latency_p99_ms'])})"
        rows.append(
            (
                "P2",
                f"frame-to-window latency, sender paced at {rate / 1e3:.1f} k frames/s",
                f"p50 {p['median_latency_p50_ms']:.1f} ms, p99 {p['median_latency_p99_ms']:.1f} ms"
                f"{each if runs > 1 else ''} over {p['windows'][0]} windows a run "
                f"({min(p['achieved_per_s']) / 1e3:.1f} k/s achieved)",
                "p99 < 20 ms",
                p["median_latency_p99_ms"] < 20,
            )
        )
    stages = r["stages"]
    top = ", ".join(f"{label} {ms:.2f}" for label, ms in list(stages["stages_ms"].items())[:6])
    rows.append(
        (
            "P2",
            f"CPU of one batch as at 20 k frames/s ({stages['batch_frames']} frames, "
            f"{stages['windows_per_batch']:.2f} windows), by stage [ms]",
            f"{stages['process_ms']:.1f} ms in all: {top}",
            "(why 20 k/s misses)",
            None,
        )
    )
    return rows


def _p3(r: dict) -> list[Row]:
    j, v, n, b, sp = r["jitter"], r["fast_virtual"], r["fast_null"], r["bounds"], r["step_split"]
    builds = r["builds"]
    c, s = builds["compiled"], builds["source"]
    return [
        (
            "P3",
            f"real-time 1 kHz TorqueBridge, {j['frames']} frames",
            f"timing error p50 {j['error_p50_ms']:.3f} ms, p99 {j['error_p99_ms']:.2f} ms; interval "
            f"jitter p50 {j['interval_jitter_p50_ms']:.3f} ms, p99 {j['interval_jitter_p99_ms']:.2f} ms",
            "p99 < 1 ms",
            j["error_p99_ms"] < 1,
        ),
        (
            "P3",
            "fast mode `Rig.step()` loop, virtual bus / null bus",
            f"{v['frames_per_s'] / 1e3:.1f} k / {n['frames_per_s'] / 1e3:.1f} k frames/s wall, "
            f"{v['frames_per_cpu_s'] / 1e3:.1f} k / {n['frames_per_cpu_s'] / 1e3:.1f} k frames/s CPU "
            f"({r['step_us_null_cpu']:.0f} us CPU a step)",
            ">= 200 k frames/s",
            v["frames_per_s"] >= 200e3,
        ),
        (
            "P3",
            f"whole chain `lgp30 run --no-record` fast mode, {r['chain']['frames'] // 1000} k frames: "
            "hand-over / `--via-bus`",
            f"{r['chain']['hand_over_frames_per_s'] / 1e3:.1f} k / "
            f"{r['chain']['via_bus_frames_per_s'] / 1e3:.1f} k frames/s wall: "
            f"**{r['chain']['ratio']:.2f}x** ({r['chain']['ratio_cpu']:.2f}x CPU)",
            ">= 200 k frames/s",
            r["chain"]["hand_over_frames_per_s"] >= 200e3 and r["chain"]["same_frames"],
        ),
        (
            "P3",
            "bounds of fast mode: `VirtualBus.send` alone; plant + driver alone",
            f"{b['send_us']:.1f} us a frame (at most {1e3 / b['send_us']:.0f} k frames/s); "
            f"{b['plant_step_us']:.1f} us a step (at most "
            f"{r['frames_per_step'] * 1e3 / b['plant_step_us']:.0f} k frames/s at "
            f"{r['frames_per_step']:.2f} frames a step)",
            "(why 200 k is out of reach)",
            None,
        ),
        (
            "P3",
            "where a fast-mode rig step goes (hand-over bus, in turns): plant + driver; + instruments "
            "and K3GN, sending nothing; + every message; a TorqueBridge frame; the K3GN poll (one a "
            "K3GNDisplay frame)",
            f"{sp['plant_driver_us']:.1f} us; {sp['no_messages_us']:.1f} us; {sp['all_messages_us']:.1f} us "
            f"({sp['frames_per_step']:.2f} frames); "
            + "".join(f"{name} {us:.1f} us a frame; " for name, us in sp["frame_us"].items())
            + f"K3GN poll {sp['k3gn_poll_us']:.0f} us",
            "(what a step costs)",
            None,
        ),
        (
            "P3",
            "compiled rig (mypyc, the install's default) vs pure Python, a process each in turns",
            f"{c['step_us_cpu']:.0f} us vs {s['step_us_cpu']:.0f} us CPU a step: "
            f"**{builds['step_ratio']:.2f}x**; "
            f"whole chain {c['chain_frames_per_s'] / 1e3:.1f} k vs {s['chain_frames_per_s'] / 1e3:.1f} k "
            f"frames/s: **{builds['chain_ratio']:.2f}x**",
            "same summary",
            builds["same_summary"],
        ),
    ]


def _p4(r: dict) -> list[Row]:
    return [
        (
            "P4",
            f"vectorised model vs scalar loop, {r['points'] // 1000} k points",
            f"{r['vectorised_s'] * 1e3:.1f} ms vs {r['loop_s_per_100k']:.1f} s: **{r['speedup']:.0f}x**",
            ">= 50x",
            r["speedup"] >= 50,
        )
    ]


def _p5(r: dict) -> list[Row]:
    ours, theirs = r["lgp30_replay"], r["can_player"]
    return [
        (
            "P5",
            f"`lgp30 replay` 1x, {ours['recorded_s']:.0f} s recorded",
            f"error p50 {ours['error_p50_ms']:.3f} ms, p99 {ours['error_p99_ms']:.3f} ms; "
            f"played in {ours['played_s']:.3f} s",
            "p99 < 1 ms; 120 +- 0.5 s",
            ours["error_p99_ms"] < 1 and abs(ours["played_s"] - ours["recorded_s"]) <= 0.5,
        ),
        (
            "P5",
            f"`python -m can.player` 1x, same frames, {theirs['recorded_s']:.0f} s",
            f"error p50 {theirs['error_p50_ms']:.3f} ms, p99 {theirs['error_p99_ms']:.3f} ms; "
            f"played in {theirs['played_s']:.3f} s",
            "(baseline)",
            None,
        ),
    ]


def _p6(r: dict) -> list[Row]:
    cpu = r["cpu_s"]
    rows: list[Row] = [
        (
            "P6",
            "start-up CPU: `lgp30 --version` / `lgp30 --help`",
            f"{cpu['--version']:.3f} s / {cpu['--help']:.3f} s (eager import of every subcommand "
            f"{cpu['eager']:.3f} s; `python -c pass` {cpu['python']:.3f} s)",
            "< 0.25 s CPU",
            max(cpu["--version"], cpu["--help"]) < 0.25,
        )
    ]
    names = [k for k in cpu if k not in ("python", "eager", "--version", "--help", "run without [mdf]")]
    rows.append(
        (
            "P6",
            "start-up CPU: `lgp30 <subcommand> --help` (its imports and parser)",
            ", ".join(f"{name} {cpu[name]:.2f} s" for name in names),
            "",
            None,
        )
    )
    rows.append(
        (
            "P6",
            "start-up CPU: `lgp30 run --help` with asammdf installed (`[mdf]`, or the test extra) vs without",
            f"{cpu['run']:.2f} s vs {cpu['run without [mdf]']:.2f} s",
            "",
            None,
        )
    )
    return rows


def _p7(r: dict) -> list[Row]:
    return [
        (
            "P7",
            f"`lgp30 campaign --matrix papers --seeds {r['seeds']}`, {r['runs']} runs, "
            f"{r['workers']} workers",
            f"{r['wall_s']:.0f} s wall (the runs alone: {r['runs_wall_sum_s']:.0f} s wall, "
            f"{r['runs_cpu_sum_s']:.0f} s CPU; median run {r['run_wall_median_s']:.1f} s)",
            "< 120 s",
            r["wall_s"] < 120,
        )
    ]


BENCHES: dict[str, tuple[Callable[[bool], dict], Callable[[dict], list[Row]]]] = {
    "P1": (bench_analyze.run, _p1),
    "P2": (bench_live.run, _p2),
    "P3": (bench_emulator.run, _p3),
    "P4": (bench_model.run, _p4),
    "P5": (bench_replay.run, _p5),
    "P6": (bench_startup.run, _p6),
    "P7": (bench_campaign.run, _p7),
}


def table(rows: list[Row]) -> str:
    """The rows as a Markdown table."""
    mark = {True: "yes", False: "**no**", None: ""}
    lines = ["| | what | measured | target | met |", "|---|---|---|---|---|"]
    lines += [f"| {i} | {what} | {got} | {target} | {mark[met]} |" for i, what, got, target, met in rows]
    return "\n".join(lines)


def write_readme(text: str, path: Path) -> None:
    """Replace the table between the markers of ``path``."""
    readme = path.read_text()
    if BEGIN not in readme or END not in readme:
        raise SystemExit(f"{path}: markers {BEGIN} / {END} not found")
    head, rest = readme.split(BEGIN, 1)
    path.write_text(f"{head}{BEGIN}\n{text}\n{END}{rest.split(END, 1)[1]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller inputs, fewer repeats (~2 min)")
    parser.add_argument("--only", default=",".join(BENCHES), help="benchmarks to run, e.g. P1,P3")
    parser.add_argument(
        "--write-readme",
        action="store_true",
        help="put the table into bench/README.md and README.md",
    )
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="write every figure here")
    args = parser.parse_args(argv)
    chosen = [name.strip().upper() for name in args.only.split(",") if name.strip()]
    unknown = [name for name in chosen if name not in BENCHES]
    if unknown:
        parser.error(f"--only: unknown benchmark(s) {unknown} (known: {', '.join(BENCHES)})")
    host = machine()
    started = time.perf_counter()
    results, rows = {}, []
    for name in chosen:
        run, to_rows = BENCHES[name]
        print(f"running {name} ...", file=sys.stderr, flush=True)
        begun = time.perf_counter()
        results[name] = run(args.quick)
        results[name]["bench_s"] = time.perf_counter() - begun
        rows += to_rows(results[name])
    elapsed = time.perf_counter() - started
    command = "python -m bench" + (" --quick" if args.quick else "")
    footer = (
        f"`{command}` in {elapsed:.0f} s on {host['nproc']} x {host['cpu']}, Python {host['python']}, "
        f"load average {host['load_1min']} at the start (wall figures are medians; CPU = process time)"
    )
    text = f"{table(rows)}\n\n{footer}"
    print(text)
    if args.json is not None:
        args.json.write_text(json.dumps({"machine": host, "results": results}, indent=1, default=str))
    if args.write_readme:
        for path in READMES:
            write_readme(text, path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
