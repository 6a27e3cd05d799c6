"""The streaming windows: speeds from edge-timed counters, slip, torque scaling, batch independence."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from daq.calibration import Calibration
from daq.windows import WindowAccumulator

CAL = Calibration(
    bridge_sensitivity_mv_v_per_nm=0.002,
    zero_offset_mv_v=0.0,
    adc_bits=24,
    default_amplifier_gain=1000.0,
    default_adc_full_scale_v=10.0,
    driven_wheels=4,
    rolling_radius_m=0.6,
    radar_pulses_per_m=130.0,
    pickup_teeth=60,
    pickup_gear_ratio=1.0,
    k3gn_display_to_mps=1 / 3.6,
    period_s=0.1,
    gate_s=0.5,
    min_speed_mps=0.3,
)
EPOCH = 1_000_000_000_000_000_000  # a whole number of windows


def pulse_frames(rate_hz: float, duration_s: float, cycle_s: float, phase_s: float = 0.0) -> dict:
    """Frames of a counter/timer input fed a constant pulse rate: cumulative count and last-edge age."""
    t = np.arange(1, round(duration_s / cycle_s) + 1) * cycle_s
    edges = np.floor((t - phase_s) * rate_hz)
    last_edge = edges / rate_hz + phase_s
    return {
        "t_ns": EPOCH + np.round(t * 1e9).astype(np.int64),
        "PulseCount": np.mod(edges, 65536),
        "LastEdgeAge": np.round(t - last_edge, 5),
        "PulseRate": np.full(t.size, rate_hz),
    }


def feed(
    acc: WindowAccumulator, v_true: float, v_theo: float, duration_s: float = 3.0, torque_counts: int = 0
):
    radar = pulse_frames(v_true * CAL.radar_pulses_per_m, duration_s, 0.01)
    radar.update(Quality=np.full(radar["t_ns"].size, 90.0), SignalValid=np.ones(radar["t_ns"].size))
    omega = v_theo / CAL.rolling_radius_m
    pickup = pulse_frames(omega * CAL.pickup_teeth / (2 * np.pi), duration_s, 0.01, phase_s=0.0031)
    pickup.update(Amplitude=np.full(pickup["t_ns"].size, 5.0), Armed=np.ones(pickup["t_ns"].size))
    n = int(duration_s / 0.001)
    torque = {
        "t_ns": EPOCH + np.arange(1, n + 1, dtype=np.int64) * 1_000_000,
        "BridgeCounts": np.full(n, float(torque_counts)),
        "Overrange": np.zeros(n),
        "ShuntCalActive": np.zeros(n),
        "ExcitationFault": np.zeros(n),
        "ExcitationSense": np.full(n, 5.0),
        "ExcitationCurrent": np.full(n, 14.0),
    }
    return {"RadarSpeed": radar, "WheelPickup": pickup, "TorqueBridge": torque}


def run(messages: dict, cuts: list[float] | None = None, acc: WindowAccumulator | None = None) -> dict:
    acc = WindowAccumulator(CAL) if acc is None else acc
    outputs = []
    edges = [0.0, *(cuts or []), 1.0]
    for lo, hi in itertools.pairwise(edges):
        for name, cols in messages.items():
            n = cols["t_ns"].size
            a, b = int(lo * n), int(hi * n)
            acc.add(name, {k: v[a:b] for k, v in cols.items()})
        out = acc.emit()
        if out:
            outputs.append(out)
    out = acc.finish()
    if out:
        outputs.append(out)
    return {k: np.concatenate([o[k] for o in outputs]) for k in outputs[0]}


def test_constant_speeds_recovered_exactly_from_edge_timing():
    rows = run(feed(WindowAccumulator(CAL), v_true=2.8, v_theo=3.5))
    valid = rows["slip_valid"]
    assert valid.sum() >= 20
    np.testing.assert_allclose(rows["v_true_mps"][valid], 2.8, rtol=2e-4)
    np.testing.assert_allclose(rows["v_theoretical_mps"][valid], 3.5, rtol=2e-4)
    np.testing.assert_allclose(rows["slip"][valid], 1 - 2.8 / 3.5, atol=3e-4)


def test_first_gate_is_invalid_and_distance_grows():
    rows = run(feed(WindowAccumulator(CAL), v_true=2.0, v_theo=2.5))
    assert not rows["slip_valid"][: CAL.gate_windows].any()
    d = rows["distance_m"]
    assert np.all(np.diff(d[np.isfinite(d)]) >= 0)
    assert d[-1] == pytest.approx(2.0 * 3.0, abs=0.05)


def test_slip_undefined_below_min_speed():
    rows = run(feed(WindowAccumulator(CAL), v_true=0.1, v_theo=0.2))
    assert not rows["slip_valid"].any()
    assert np.isnan(rows["slip"]).all()


def test_torque_chain_counts_to_force():
    counts = 1_000_000
    rows = run(feed(WindowAccumulator(CAL), 2.0, 2.5, torque_counts=counts))
    volts = counts / 2**23 * 10.0
    torque = 1000 * volts / 1000.0 / 5.0 / 0.002
    ok = rows["force_valid"]
    np.testing.assert_allclose(rows["hub_torque_nm"][ok], torque, rtol=1e-12)
    np.testing.assert_allclose(rows["tractive_force_n"][ok], torque * 4 / 0.6, rtol=1e-12)


def test_overrange_invalidates_force_for_the_gate():
    msgs = feed(WindowAccumulator(CAL), 2.0, 2.5, torque_counts=5000)
    msgs["TorqueBridge"]["Overrange"][1500] = 1  # at 1.5 s
    rows = run(msgs)
    t = (rows["t_ns"] - EPOCH) / 1e9
    bad = ~rows["force_valid"]
    assert bad[(t > 1.5) & (t <= 2.0 + 1e-9)].all()
    assert not bad[(t > 2.05) & (t < 2.95)].any()
    assert np.isnan(rows["tractive_force_n"][bad]).all()


def test_lost_frames_do_not_change_speeds():
    full = feed(WindowAccumulator(CAL), 2.2, 2.9)
    lossy = {k: dict(v) for k, v in full.items()}
    keep = np.ones(full["RadarSpeed"]["t_ns"].size, bool)
    keep[50:53] = False  # three radar frames lost inside one window
    lossy["RadarSpeed"] = {k: v[keep] for k, v in full["RadarSpeed"].items()}
    a, b = run(full), run(lossy)
    np.testing.assert_array_equal(a["v_true_mps"], b["v_true_mps"])


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.01, 0.99), min_size=0, max_size=6).map(sorted))
def test_result_does_not_depend_on_batching(cuts):
    msgs = feed(WindowAccumulator(CAL), 2.4, 3.1, torque_counts=123456)
    whole, split = run(msgs), run(msgs, cuts)
    assert whole.keys() == split.keys()
    for k in whole:
        np.testing.assert_array_equal(whole[k], split[k], err_msg=k)


def test_calibration_rejects_impossible_values():
    from model.errors import ParameterError

    with pytest.raises(ParameterError, match="rolling_radius_m"):
        dataclasses.replace(CAL, rolling_radius_m=-1.0)
    with pytest.raises(ParameterError, match="gate_s"):
        dataclasses.replace(CAL, gate_s=0.25)


def test_frames_for_windows_already_closed_are_counted_late():
    msgs = feed(WindowAccumulator(CAL), 2.4, 3.1)
    acc = WindowAccumulator(CAL)
    radar = msgs["RadarSpeed"]
    held = (radar["t_ns"] > EPOCH + 1_000_000_000) & (radar["t_ns"] <= EPOCH + 1_300_000_000)
    for name, cols in msgs.items():
        keep = ~held if name == "RadarSpeed" else slice(None)
        acc.add(name, {k: v[keep] for k, v in cols.items()})
    assert acc.emit() is not None and acc.late == 0
    acc.add("RadarSpeed", {k: v[held] for k, v in radar.items()})  # 30 frames, over 1.7 s late
    assert acc.late == int(held.sum()) == 30
    assert acc.emit() is None  # no window reopened


def test_frames_in_order_are_never_late():
    acc = WindowAccumulator(CAL)
    rows = run(feed(WindowAccumulator(CAL), 2.4, 3.1), [0.1, 0.35, 0.5, 0.9], acc)
    assert rows["t_ns"].size == 31 and acc.late == 0  # 3 s of frames: windows ending 0.1 .. 3.1 s
