"""Edges from a growing phase and the counter/timer input (count wrap, rate, edge age)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from bridge.dbc import load_database, signal_modulus
from sensors.noise import NormalStream
from sensors.pulses import COUNT_MODULUS, MAX_EDGE_AGE_S, MAX_PULSE_RATE_HZ, PhaseEdges, PulseInput

steps = st.lists(st.floats(min_value=0.0, max_value=7.5), min_size=1, max_size=60)
offsets = st.lists(st.floats(min_value=-0.45, max_value=0.45), min_size=1, max_size=12)


@example(start=-5e-324, increments=[2.0], pitch=[0.0])  # the edge's fraction once underflowed to 0
@given(start=st.floats(min_value=-50.0, max_value=50.0), increments=steps, pitch=offsets)
def test_every_threshold_crossed_gives_one_edge_in_order(start, increments, pitch) -> None:
    edges = PhaseEdges(np.array(pitch), start)
    crossed = []
    phase = start
    for dphase in increments:
        for index, fraction in edges.advance(dphase):
            threshold = index + pitch[index % len(pitch)]
            assert phase < threshold <= phase + dphase
            assert 0.0 < fraction <= 1.0
            assert math.isclose(phase + fraction * dphase, threshold, abs_tol=1e-9)
            crossed.append(index)
        phase += dphase
    expected = [
        n
        for n in range(math.floor(start) - 1, math.ceil(phase) + 2)
        if start < n + pitch[n % len(pitch)] <= phase
    ]
    assert crossed == expected


def test_count_wraps_at_2_to_the_16_and_the_rate_clips_at_the_dbc_maximum() -> None:
    counter = PulseInput(0.0, NormalStream(np.random.default_rng(0)))
    for n in range(70_000):
        counter.edge(n * 1_000_000, n * 1_000_000, n * 1_000_000)
    last_ns = 69_999 * 1_000_000
    sample = counter.sample(last_ns)
    assert sample.pulse_count == 70_000 % COUNT_MODULUS
    assert sample.pulse_rate == pytest.approx(1000.0)
    counter.edge(last_ns + 100_000, last_ns, last_ns + 100_000)  # a 10 kHz period
    assert counter.sample(last_ns + 100_000).pulse_rate == MAX_PULSE_RATE_HZ


def test_rate_is_the_last_period_then_decays_with_the_age() -> None:
    counter = PulseInput(0.0, NormalStream(np.random.default_rng(0)))
    assert counter.sample(0).pulse_rate == 0.0 and counter.sample(0).last_edge_age == MAX_EDGE_AGE_S
    counter.edge(0, 0, 0)
    counter.edge(10_000_000, 0, 10_000_000)
    assert counter.sample(15_000_000).pulse_rate == pytest.approx(100.0)
    assert counter.sample(15_000_000).last_edge_age == pytest.approx(0.005)
    assert counter.sample(50_000_000).pulse_rate == pytest.approx(25.0)
    late = counter.sample(10_000_000 + 700_000_000)
    assert late.pulse_rate == 0.0 and late.last_edge_age == MAX_EDGE_AGE_S


@given(jitter_us=st.floats(min_value=0.0, max_value=500.0), seed=st.integers(0, 2**32 - 1))
def test_jittered_edges_stay_in_their_step_and_in_order(jitter_us, seed) -> None:
    counter = PulseInput(jitter_us * 1e-6, NormalStream(np.random.default_rng(seed)))
    last = -1
    for n in range(50):
        start, end = n * 1_000_000, (n + 1) * 1_000_000
        counter.edge(start + 500_000, start, end)
        edge_ns = end - round(counter.sample(end).last_edge_age * 1e9)
        assert start <= edge_ns <= end and edge_ns >= last
        last = edge_ns


@pytest.mark.parametrize("message", ["RadarSpeed", "WheelPickup"])
def test_the_pulse_inputs_limits_are_the_dbcs(message: str) -> None:
    """The instrument's count width, rate and edge-age limits are what its DBC message can carry."""
    signals = {s.name: s for s in load_database().get_message_by_name(message).signals}
    assert signal_modulus(message, "PulseCount") == COUNT_MODULUS
    assert signals["PulseRate"].maximum == MAX_PULSE_RATE_HZ
    assert signals["LastEdgeAge"].maximum == MAX_EDGE_AGE_S
