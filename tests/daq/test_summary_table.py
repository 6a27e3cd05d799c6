"""The summary table: the rows of a clean run, and the counters that appear when something happened."""

from __future__ import annotations

from daq.summary import format_table

CLEAN = {
    "distance_m": 197.422,
    "duration_s": 65.8,
    "frames_received": 80368,
    "frames_lost": 0,
    "frames_rejected": 0,
    "error_frames": 0,
    "queue_overflow": 0,
    "frames_late": 0,
    "tractive_force_kn_mean": 9.1158,
    "slip_mean": 0.13593,
    "model_variability_pct": 42.504,
    "stuck_events": 0,
    "mobility": {
        "measured": "mobile",
        "model": "at_risk",
        "agree": False,
        "reasons": {
            "measured": ["covered 197 m of the 200 m path in 66 s", "never stood"],
            "model": ["ground pressure 40.2 kPa > 17 kPa"],
        },
    },
    "model_setup": {
        "load_per_patch_n": 6500.0,
        "n_patches": 4,
        "deflection_m": 0.0199,
        "width_m": 0.4431,
        "contact_length_m": 0.3071,
        "critical_sinkage_m": 0.1,
    },
    "recording": None,
}

GOLDEN = """\
distance             197.422 m
duration             65.8 s
frames received      80368
frames lost          0
frames rejected      0
mean tractive force  9.1158 kN
mean slip            13.59 %
model variability    42.504 %
stuck events         0
mobility (measured)  mobile: covered 197 m of the 200 m path in 66 s; never stood
mobility (model)     at_risk: ground pressure 40.2 kPa > 17 kPa
mobility agree       no
model set-up         W/4 = 6.50 kN per patch, deflection 0.0199 m, width 0.4431 m, contact length \
0.3071 m, critical sinkage 0.1 m
recording            n/a"""


def test_a_clean_run_prints_the_golden_table():
    assert format_table(CLEAN) == GOLDEN


def test_error_frames_overflow_and_late_frames_show_when_any():
    lines = format_table({**CLEAN, "error_frames": 12, "frames_late": 30}).splitlines()
    assert lines[5:7] == ["error frames         12", "frames late          30"]
    assert not any(line.startswith("queue overflow") for line in lines)
