"""The reliability campaign: >= 1 M fuzzed CAN frames and >= 100 k serial chunks, counted, into
``docs/reliability.md``.

CAN: fuzzed frames (``tests/reliability/reliability_harness.py``) through ``Pipeline.process`` and,
fewer, through a virtual bus and the receive thread; every count is checked against the independent
per-frame classification. Serial: random and mutated chunks into the CompoWay/F and Modbus servers,
each followed by a valid frame that must be answered. A failed check or an exception is a crash.
Run: ``.venv/bin/python bench/reliability_campaign.py [--frames N] [--chunks N]`` (a few minutes).
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
import traceback
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "reliability"))

from reliability_harness import CanFuzzer, ReferenceJumps, reference_counts, serial_inputs  # noqa: E402

from bridge.batch_decode import REJECT_REASONS  # noqa: E402
from bridge.bus import open_bus  # noqa: E402
from bridge.dbc import load_database  # noqa: E402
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


def _guarded(name: str, job, *args) -> tuple[dict, str | None]:
    try:
        return job(*args), None
    except Exception:  # a crash is the campaign's finding, reported rather than raised
        return {}, f"{name}: {traceback.format_exc(limit=3)}"


def report(
    can_fast: dict, can_slow: dict, ser: dict, crashes: list[str], seconds: float, command: str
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
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000, help="CAN frames into the pipeline")
    parser.add_argument("--bus-frames", type=int, default=50_000, help="CAN frames through the bus")
    parser.add_argument("--chunks", type=int, default=100_000, help="serial chunks per protocol")
    parser.add_argument("--output", type=Path, default=REPORT)
    args = parser.parse_args(argv)
    rngs = [np.random.default_rng([SEED, stream]) for stream in range(3)]
    start = time.perf_counter()
    crashes: list[str] = []
    results = []
    for name, job, n, rng in (
        ("can pipeline", can_pipeline, args.frames, rngs[0]),
        ("can bus", can_bus, args.bus_frames, rngs[1]),
        ("serial", serial, args.chunks, rngs[2]),
    ):
        result, crash = _guarded(name, job, n, rng)
        results.append(result)
        crashes += [crash] if crash else []
        print(f"{name}: {result}", flush=True)
    given = sys.argv[1:] if argv is None else argv
    command = " ".join([".venv/bin/python bench/reliability_campaign.py", *given])
    text = report(*results, crashes, time.perf_counter() - start, command)
    previous = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
    if KEPT_FROM in previous:
        text += "\n" + previous[previous.index(KEPT_FROM) :]
    args.output.write_text(text, encoding="utf-8")
    failed = crashes or not all(r.get("exact", True) for r in results[:2]) or results[2].get("unanswered")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
