"""Recordings and configs are parsed, never executed; MCAP lengths never become allocations;
network servers bind to localhost unless told otherwise."""

from __future__ import annotations

import re
import struct
import subprocess
import sys
import textwrap

import pytest
from conftest import ROOT

from daq.dashboard.options import add_rerun_arguments

SOURCES = [p for d in ("daq", "bridge", "model", "sensors", "bench") for p in (ROOT / d).rglob("*.py")]
FORBIDDEN = re.compile(r"\bpickle\b|\beval\(|\bexec\(|yaml\.load\(|shell\s*=\s*True|marshal\.loads")


def test_no_code_from_data_anywhere_in_the_sources():
    assert len(SOURCES) > 50
    hits = [
        f"{p.relative_to(ROOT)}:{n}: {line.strip()}"
        for p in SOURCES
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if FORBIDDEN.search(line)
    ]
    assert hits == []


def test_rerun_serve_binds_to_localhost_by_default():
    import argparse

    parser = argparse.ArgumentParser()
    add_rerun_arguments(parser)
    assert parser.parse_args([]).rerun_bind == "127.0.0.1"


MAGIC = b"\x89MCAP0\r\n"
CRAFTED = {
    # a Chunk record claiming 2**62 bytes
    "record length": MAGIC + struct.pack("<BQ", 0x06, 2**62) + b"\0" * 64,
    # a Chunk within its record whose uncompressed size is 1 GiB - 1 and records length 2**60
    "chunk sizes": MAGIC
    + struct.pack("<BQ", 0x06, 8 * 3 + 4 + 4 + 8 + 16)
    + struct.pack("<QQQI", 0, 0, (1 << 30) - 1, 0)
    + struct.pack("<I", 0)
    + struct.pack("<Q", 2**60)
    + b"\0" * 16,
    # a Schema whose name length is 2**32 - 1
    "string length": MAGIC + struct.pack("<BQ", 0x03, 16) + struct.pack("<HI", 1, 2**32 - 1) + b"\0" * 10,
}


@pytest.mark.parametrize("name", sorted(CRAFTED))
def test_crafted_lengths_do_not_allocate(tmp_path, name):
    path = tmp_path / f"{name.replace(' ', '_')}.mcap"
    path.write_bytes(CRAFTED[name])
    script = textwrap.dedent(
        f"""
        import resource
        from daq.mcapio import RecordingReader
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        with RecordingReader({str(path)!r}) as reader:
            frames = sum(len(b) for b in reader.iter_frames())
            windows = sum(len(w) for w in reader.iter_windows())
            report = reader.report
        grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
        print(frames, windows, report.complete, grown)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    frames, windows, complete, grown_kib = done.stdout.split()
    assert (frames, windows, complete) == ("0", "0", "False")
    assert int(grown_kib) < 20_000  # KiB
