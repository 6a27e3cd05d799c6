"""R4: faults injected through the scenario are flagged in the derived data, and the affected values
are invalid (NaN, ``*_valid`` False), in the live windows and in the recording's derived channels."""

from __future__ import annotations

import json

import numpy as np
import pytest

from daq.cli.run import FAST_EPOCH_NS
from daq.mcapio import RecordingReader
from daq.records import FAULT_BITS

#: (target, fault, start_s, end_s, fault bit, column that must be invalid)
FAULTS = [
    ("torque", "open_arm", 3.0, 4.0, "bridge_excitation", "force_valid"),
    ("torque", "saturation", 5.0, 6.0, "bridge_overrange", "force_valid"),
    ("radar", "dropout", 7.0, 8.0, "radar_invalid", "slip_valid"),
    ("pickup", "open_coil", 9.0, 10.0, "pickup_unarmed", "slip_valid"),
    ("k3gn", "offline", 11.0, 13.0, "k3gn_comms", None),
    ("can", "error_frames", 14.0, 15.0, "error_frames", None),
    ("can", "bus_off", 16.0, 17.0, None, "slip_valid"),
]


@pytest.fixture(scope="module")
def faulty_run(tmp_path_factory):
    import subprocess

    from conftest import LGP30, ROOT

    folder = tmp_path_factory.mktemp("faults")
    scenario = folder / "faulty.toml"
    scenario.write_text(
        'base = "26kn-15pct-12kmh"\ndistance_m = 70.0\n'
        + "".join(
            f'[[faults]]\ntarget = "{t}"\nfault = "{f}"\nstart_s = {a}\nend_s = {b}\n'
            for t, f, a, b, _, _ in FAULTS
        )
    )
    record = folder / "faulty.mcap"
    done = subprocess.run(
        [*LGP30, "run", "--scenario", str(scenario), "--json", "--record", str(record)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    with RecordingReader(record) as reader:
        windows = list(reader.iter_windows())
        assert reader.report.complete
    columns = {k: np.concatenate([getattr(w, k) for w in windows]) for k in vars(windows[0])}
    columns["t_s"] = (columns["t_ns"] - FAST_EPOCH_NS) / 1e9
    return json.loads(done.stdout), columns


def _during(w: dict, start_s: float, end_s: float) -> np.ndarray:
    """Windows that end well inside the fault (after the instrument's reaction, before it clears)."""
    return (w["t_s"] > start_s + 0.3) & (w["t_s"] <= end_s)


@pytest.mark.slow
@pytest.mark.parametrize(("target", "fault", "start", "end", "bit", "invalid"), FAULTS)
def test_fault_is_flagged_and_its_values_invalid(faulty_run, target, fault, start, end, bit, invalid):
    _, w = faulty_run
    during = _during(w, start, end)
    assert during.sum() >= 5
    if bit is not None:
        assert np.all(w["faults"][during] & FAULT_BITS[bit]), (fault, w["faults"][during])
    if invalid is not None:
        value = "tractive_force_n" if invalid == "force_valid" else "slip"
        assert not w[invalid][during].any()
        assert np.all(np.isnan(w[value][during]))


@pytest.mark.slow
def test_invalid_values_are_nan_everywhere_and_clean_stretches_are_valid(faulty_run):
    summary, w = faulty_run
    for flag, value in (("force_valid", "tractive_force_n"), ("slip_valid", "slip")):
        assert np.all(np.isnan(w[value][~w[flag]])) and np.all(np.isfinite(w[value][w[flag]]))
    clean = (w["t_s"] > 19.0) & (w["faults"] == 0)
    assert clean.sum() > 20 and w["slip_valid"][clean].mean() > 0.9 and w["force_valid"][clean].all()
    # the bus-off second: gaps of a second, longer than the counters can resolve, reported apart
    assert summary["error_frames"] > 0 and summary["counter_gaps_unresolved"] > 0
