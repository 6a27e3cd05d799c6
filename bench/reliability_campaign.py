"""The reliability campaign: >= 1 M fuzzed CAN frames, >= 100 k serial chunks, hostile users' files
and command-line numbers, counted, into ``docs/reliability.md``.

CAN: fuzzed frames (``tests/reliability/reliability_harness.py``) through ``Pipeline.process`` and,
fewer, through a virtual bus and the receive thread; every count is checked against the independent
per-frame classification. Serial: random and mutated chunks into the CompoWay/F and Modbus servers,
each followed by a valid frame that must be answered. Files: the shipped scenario, calibration,
K3GN and instrument files mutated by class of bad input (``tests/reliability/file_harness.py``) and
special files (FIFO, /dev/zero, oversize, deep nesting), each loaded in a thread with a time limit.
Command line: every bounded numeric option of every subcommand given nan, inf, 1e308, -1e308, -1
and a word. A failed check or an exception is a crash.
Run: ``.venv/bin/python bench/reliability_campaign.py [--frames N] [--chunks N] [--files N]`` (a few
minutes).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import threading
import time
import traceback
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "reliability"))

import tomli_w  # noqa: E402
from file_harness import LOADERS, MUST_REFUSE, SPECIAL, mutated_files, outcome  # noqa: E402
from reliability_harness import CanFuzzer, ReferenceJumps, reference_counts, serial_inputs  # noqa: E402

from bridge.batch_decode import REJECT_REASONS  # noqa: E402
from bridge.bus import open_bus  # noqa: E402
from bridge.dbc import load_database  # noqa: E402
from daq.cli import build_parser  # noqa: E402
from daq.cli._setup import calibration_for, comparison_for, site_of  # noqa: E402
from daq.live import log_bus  # noqa: E402
from daq.pipeline import Pipeline  # noqa: E402
from model.scenario import load_scenario  # noqa: E402
from sensors.k3gn import CompowayFServer, K3GNMeter, K3GNServices, ModbusServer, load_config  # noqa: E402
from sensors.k3gn.compowayf import encode_command, encode_read  # noqa: E402
from sensors.k3gn.modbus import encode_read_holding, with_crc  # noqa: E402

REPORT = ROOT / "docs" / "reliability.md"
#: the report's text from this line on is written by hand and kept when the campaign rewrites the rest
KEPT_FROM = "<!-- reliability: written by hand below, kept by bench/reliability_campaign.py -->"
SEED = 2009
ECHO = encode_command(1, "0801", "ABC")
ECHO_REPLY = b"\x0201000008010000ABC\x03\x4b"
MODBUS_ECHO = with_crc(bytes.fromhex("01 08 00 00 12 34"))


def _pipeline() -> Pipeline:
    site = site_of(load_scenario("26kn-15pct-12kmh"))
    return Pipeline(calibration_for(site, None), comparison_for(site))


def can_pipeline(n_frames: int, rng: np.random.Generator) -> dict:
    """Fuzzed frames straight into the pipeline, in batches of random size."""
    db, fuzzer, pipeline = load_database(), CanFuzzer(rng), _pipeline()
    expected: Counter[str] = Counter()
    sent = windows = 0
    jumps = ReferenceJumps(db)
    while sent < n_frames:
        batch = fuzzer.batch(min(int(rng.integers(1, 16384)), n_frames - sent))
        expected += reference_counts(db, batch, jumps)[0]
        sent += len(batch)
        out = pipeline.process(batch)
        windows += 0 if out is None else len(out)
    pipeline.finish()
    return _outcome(pipeline, expected, sent) | {"windows": windows}


def can_bus(n_frames: int, rng: np.random.Generator) -> dict:
    """Fuzzed frames through a python-can virtual bus and the logger's receive thread."""
    import can

    db, frames = load_database(), CanFuzzer(rng).batch(n_frames)
    expected = reference_counts(db, frames, ReferenceJumps(db))[0]
    channel = f"reliability-campaign-{time.monotonic_ns()}"
    sender, receiver_bus = open_bus("virtual", channel), open_bus("virtual", channel)
    pipeline = _pipeline()
    try:
        for i in range(n_frames):
            sender.send(
                can.Message(
                    timestamp=int(frames.t_ns[i]) / 1e9,
                    arbitration_id=int(frames.arbitration_id[i]),
                    is_extended_id=bool(frames.is_extended[i]),
                    is_remote_frame=bool(frames.is_remote[i]),
                    is_error_frame=bool(frames.is_error[i]),
                    dlc=int(frames.dlc[i]),
                    data=bytes(frames.data[i, : min(int(frames.dlc[i]), 8)]),
                    check=False,
                )
            )
        receiver = log_bus(
            receiver_bus, pipeline, stop=threading.Event(), expected_frames=lambda: n_frames, duration_s=300
        )
    finally:
        sender.shutdown()
        receiver_bus.shutdown()
    pipeline.finish()
    return _outcome(pipeline, expected, n_frames) | {"overflow": receiver.overflow}


def _outcome(pipeline: Pipeline, expected: Counter[str], sent: int) -> dict:
    stats = pipeline.stats
    exact = (
        stats.received == sent
        and stats.decoded == expected["decoded"]
        and all(stats.rejected[r] == expected[r] for r in stats.rejected)
    )
    return {
        "frames": sent,
        "received": stats.received,
        "decoded": stats.decoded,
        "rejected": dict(stats.rejected),
        "reference": dict(expected),
        "exact": exact,
        "lost": stats.lost_total,
        "unresolved": stats.unresolved_total,
        "error_frames": stats.error_frames,
    }


def _services() -> K3GNServices:
    meter = K3GNMeter(load_config())
    for k in range(300):
        meter.update(k * 1_000_000, 12e-3)
    return K3GNServices(meter)


def serial(n_chunks: int, rng: np.random.Generator) -> dict:
    """Random and mutated chunks into both servers; each followed by a valid frame that must be answered."""
    compoway, modbus = CompowayFServer(_services(), 1), ModbusServer(_services(), 1)
    compoway_valid = [encode_read(1, 0xC0, 0x0001, 2), encode_command(1, "0503"), ECHO]
    modbus_valid = [encode_read_holding(1, 0x0002, 4), MODBUS_ECHO]
    out = {"chunks": 2 * n_chunks, "unanswered": 0, "slowest_feed_ms": 0.0}
    for chunk in serial_inputs(rng, compoway_valid, n_chunks):
        start = time.perf_counter()
        compoway.feed(chunk)
        out["slowest_feed_ms"] = max(out["slowest_feed_ms"], 1e3 * (time.perf_counter() - start))
        out["unanswered"] += not compoway.feed(ECHO + ECHO).endswith(ECHO_REPLY)
    for chunk in serial_inputs(rng, modbus_valid, n_chunks):
        start = time.perf_counter()
        modbus.feed(chunk)
        modbus.silence()
        out["slowest_feed_ms"] = max(out["slowest_feed_ms"], 1e3 * (time.perf_counter() - start))
        out["unanswered"] += modbus.feed(MODBUS_ECHO) + modbus.silence() != MODBUS_ECHO
    return out


#: a file load that has not returned after this long is a hang [s]
HANG_S = 10.0
#: hostile command-line values, each refused by every bounded option
CLI_VALUES = ("nan", "inf", "-inf", "1e308", "-1e308", "-1", "word")
#: the numeric options of every subcommand (daq/cli/*.py)
CLI_OPTIONS = {
    "run": ["--seed", "--distance", "--bitrate"],
    "log": ["--seed", "--distance", "--duration", "--bitrate", "--data-bitrate"],
    "emulate": ["--seed", "--distance", "--duration", "--bitrate", "--data-bitrate"],
    "analyze": ["--seed", "--distance"],
    "replay": ["--rate", "--loop", "--start", "--end", "--skip-gaps", "--bitrate", "--data-bitrate"],
    "gateway": ["--unit", "--baud", "--timeout", "--duration", "--bitrate", "--data-bitrate"],
    "k3gn": ["--unit", "--baud", "--speed-kmh"],
    "model": [
        "--load-kn",
        "--deflection-m",
        "--width-m",
        "--slip",
        "--seed",
        "--n-share",
        "--n-ruts",
        "--critical-sinkage-m",
    ],
}
#: what a subcommand needs besides the option under test
CLI_PREFIX = {"analyze": ["x.mcap"], "replay": ["x.mcap"], "gateway": ["--port", "/dev/null"]}


def _timed_outcome(kind: str, path: Path) -> tuple[str, str]:
    box: list[tuple[str, str]] = []
    worker = threading.Thread(target=lambda: box.append(outcome(kind, path)), daemon=True)
    worker.start()
    worker.join(HANG_S)
    return box[0] if box else ("hang", f"no answer in {HANG_S:g} s")


def files(per_class: int, rng: np.random.Generator) -> dict:
    """Hostile files at every loader: per class, cases tried and what they gave."""
    table: dict[str, Counter[str]] = {}
    failures: list[str] = []
    examples: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(kind, name, tomli_w.dumps(t)) for kind, name, t in mutated_files(rng, per_class)]
        for i, (kind, name, text) in enumerate(cases):
            path = Path(tmp) / f"{i}.toml"
            path.write_text(text, encoding="utf-8")
            result, message = _timed_outcome(kind, path)
            must = name in MUST_REFUSE
            ok = result == "refused" or (result == "loaded" and not must)
            table.setdefault(name, Counter())[result if ok else f"FAIL {result}"] += 1
            failures += [] if ok else [f"{kind} {name}: {result} {message}"[:300]]
            if result == "refused":
                examples.setdefault(name, message.replace(tmp, "<tmp>"))
        for j, (name, (make, _)) in enumerate(SPECIAL.items()):
            for kind in LOADERS:
                case = Path(tmp) / f"special-{j}-{kind}"
                case.mkdir()
                result, message = _timed_outcome(kind, make(case))
                table.setdefault(name, Counter())[result if result == "refused" else f"FAIL {result}"] += 1
                failures += [] if result == "refused" else [f"{kind} {name}: {result} {message}"[:300]]
                if result == "refused":
                    examples.setdefault(name, message.replace(tmp, "<tmp>"))
    classes = {k: dict(v) for k, v in table.items()}
    return {"classes": classes, "failures": failures, "examples": examples}


def cli_numbers() -> dict:
    """Every numeric option of CLI_OPTIONS given each of CLI_VALUES (as ``--option=value``, the form
    that passes a value starting with '-'): refused on one line naming the option, or a failure."""
    parser, tried, refused, failures = build_parser(), 0, 0, []
    for command, options in CLI_OPTIONS.items():
        for option in options:
            for value in CLI_VALUES:
                tried += 1
                err = io.StringIO()
                with contextlib.redirect_stderr(err), contextlib.suppress(SystemExit):
                    parser.parse_args([command, *CLI_PREFIX.get(command, []), f"{option}={value}"])
                    failures.append(f"{command} {option} {value}: accepted")
                    continue
                lines = err.getvalue().strip().splitlines()
                good = len(lines) == 1 and option in lines[0] and "Traceback" not in err.getvalue()
                refused += good
                failures += [] if good else [f"{command} {option} {value}: {err.getvalue()!r}"]
    return {"tried": tried, "refused": refused, "failures": failures}


def _guarded(name: str, job, *args) -> tuple[dict, str | None]:
    try:
        return job(*args), None
    except Exception:  # a crash is the campaign's finding, reported rather than raised
        return {}, f"{name}: {traceback.format_exc(limit=3)}"


def report(
    can_fast: dict,
    can_slow: dict,
    ser: dict,
    hostile: dict,
    cli: dict,
    crashes: list[str],
    seconds: float,
    command: str,
) -> str:
    """The generated part of ``docs/reliability.md``."""
    reasons = REJECT_REASONS
    lines = [
        "# Reliability campaign",
        "",
        f"Generated by `{command}` (seed {SEED}, {seconds:.0f} s). The CI part is `tests/reliability/`.",
        "Inputs are drawn by `tests/reliability/reliability_harness.py`; every CAN count is checked against",
        "an independent per-frame classification with cantools.",
        "",
        "## Crashes",
        "",
        f"{len(crashes)} crashes." + ("" if not crashes else "\n\n```\n" + "\n".join(crashes) + "\n```"),
        "",
        "## CAN input",
        "",
        "| path | frames | decoded | "
        + " | ".join(reasons)
        + " | counts exact | lost (counter residues) | counter gaps unresolved |",
        "|---|---|---|" + "---|" * len(reasons) + "---|---|---|",
    ]
    for name, r in (("Pipeline.process", can_fast), ("virtual bus + receive thread", can_slow)):
        if r:
            rejected = " | ".join(str(r["rejected"][k]) for k in reasons)
            exact = "yes" if r["exact"] else "**no**"
            lines.append(
                f"| {name} | {r['frames']} | {r['decoded']} | {rejected} | {exact} | {r['lost']} "
                f"| {r['unresolved']} |"
            )
    lines += [
        "",
        "Data lost by the logger: received - decoded - rejected = 0 on both paths when the counts are exact;",
        f"receive-queue overflow: {can_slow.get('overflow', 'n/a')}. 'lost' and 'unresolved' are what the",
        "rolling counters report for the fuzzer's counter jumps and off-cycle timing, not frames the logger",
        "dropped. `implausible_jump`: radar and pickup frames whose PulseCount moved faster than the DBC's",
        "PulseRate range allows (the fuzzer's valid frames jump by 100 pulses or more 2 % of the time).",
        "",
        "## Serial input (K3GN servers)",
        "",
        f"{ser.get('chunks', 0)} random and mutated chunks (half CompoWay/F, half Modbus RTU); valid frames",
        f"left unanswered after a chunk: {ser.get('unanswered', 'n/a')}; slowest feed "
        f"{ser.get('slowest_feed_ms', float('nan')):.2f} ms.",
        "",
        *_bad_input_lines(hostile, cli),
    ]
    return "\n".join(lines)


def _bad_input_lines(hostile: dict, cli: dict) -> list[str]:
    """The bad-input part of the report: hostile files by class, command-line numbers."""
    outcomes = ("refused", "loaded")
    classes = hostile.get("classes", {})
    lines = [
        "## Bad input (users' files and command-line numbers)",
        "",
        "Each shipped scenario, calibration, K3GN and instrument file mutated by class (a number",
        "replaced at a drawn key, a key added or dropped: `tests/reliability/file_harness.py`), and",
        "special files, loaded by the project's loaders (a hang is no answer within "
        f"{HANG_S:g} s). Passed: refused with one",
        "`ParameterError` line naming the file, key and value; or, for a class that can be valid at",
        "some keys (1e-300 where 0 is allowed, a dropped key the base supplies), loaded with only",
        f"finite numbers. Must be refused everywhere: {', '.join(MUST_REFUSE)}; and every special file.",
        "",
        "| class | cases | passed | refused | loaded | failed (what it gave) |",
        "|---|---|---|---|---|---|",
    ]
    for name, counts in classes.items():
        failed = {k.removeprefix("FAIL "): v for k, v in counts.items() if k.startswith("FAIL ")}
        total = sum(counts.values())
        shown = ", ".join(f"{v} {k}" for k, v in failed.items()) or "0"
        passed = total - sum(failed.values())
        lines.append(
            f"| {name} | {total} | {passed} | "
            + " | ".join(str(counts.get(k, 0)) for k in outcomes)
            + f" | {shown} |"
        )
    lines += ["", "What each class now gives (the first refusal drawn):", ""]
    lines += [f"- {name}: `{text}`" for name, text in hostile.get("examples", {}).items()]
    tried = sum(sum(c.values()) for c in classes.values())
    failures = hostile.get("failures", [])
    n_options = sum(len(v) for v in CLI_OPTIONS.values())
    lines += [
        "",
        f"{tried} files tried, {tried - len(failures)} passed, {len(failures)} failed."
        + ("" if not failures else "\n\n```\n" + "\n".join(failures) + "\n```"),
        "",
        f"Command line: {cli.get('tried', 0)} cases ({n_options} numeric options of {len(CLI_OPTIONS)} "
        f"subcommands x {', '.join(CLI_VALUES)}, given as `--option=value`);",
        f"refused on one line naming the option with exit status 2: {cli.get('refused', 0)}.",
        "" if not cli.get("failures") else "\n```\n" + "\n".join(cli["failures"]) + "\n```\n",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000, help="CAN frames into the pipeline")
    parser.add_argument("--bus-frames", type=int, default=50_000, help="CAN frames through the bus")
    parser.add_argument("--chunks", type=int, default=100_000, help="serial chunks per protocol")
    parser.add_argument("--files", type=int, default=25, help="hostile files per class and kind of file")
    parser.add_argument("--output", type=Path, default=REPORT)
    args = parser.parse_args(argv)
    rngs = [np.random.default_rng([SEED, stream]) for stream in range(4)]
    start = time.perf_counter()
    crashes: list[str] = []
    results = []
    for name, job, n, rng in (
        ("can pipeline", can_pipeline, args.frames, rngs[0]),
        ("can bus", can_bus, args.bus_frames, rngs[1]),
        ("serial", serial, args.chunks, rngs[2]),
        ("files", files, args.files, rngs[3]),
    ):
        result, crash = _guarded(name, job, n, rng)
        results.append(result)
        crashes += [crash] if crash else []
        print(f"{name}: {result}", flush=True)
    cli, crash = _guarded("cli", cli_numbers)
    results.append(cli)
    crashes += [crash] if crash else []
    print(f"cli: {cli}", flush=True)
    given = sys.argv[1:] if argv is None else argv
    command = " ".join([".venv/bin/python bench/reliability_campaign.py", *given])
    text = report(*results, crashes, time.perf_counter() - start, command)
    previous = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
    if KEPT_FROM in previous:
        text += "\n" + previous[previous.index(KEPT_FROM) :]
    args.output.write_text(text, encoding="utf-8")
    failed = (
        crashes
        or not all(r.get("exact", True) for r in results[:2])
        or results[2].get("unanswered")
        or results[3].get("failures")
        or cli.get("failures")
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
