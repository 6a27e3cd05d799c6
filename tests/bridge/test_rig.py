"""The rig: deterministic frames, the DBC's cycle times, K3GN over its protocol, faults."""

from __future__ import annotations

import dataclasses

import can
import numpy as np
import pytest

from bridge.batch_decode import BatchDecoder
from bridge.dbc import cycle_time_ns, load_database
from bridge.frames import frames_from_messages
from bridge.handover import HandOverBus
from bridge.publisher import Publisher
from bridge.rig import Rig, TruthWindows
from model.errors import ParameterError
from model.plant.truth import Truth
from model.scenario import FaultSpec, load_scenario

EPOCH_NS = 1_230_768_000 * 10**9


@pytest.fixture(scope="module")
def ten_seconds(emulate) -> list[can.Message]:
    return emulate(10.0)


def test_same_scenario_and_seed_give_identical_frames(ten_seconds, emulate):
    again = emulate(10.0)
    assert len(again) == len(ten_seconds)
    for a, b in zip(ten_seconds, again, strict=True):
        assert (a.timestamp, a.arbitration_id, bytes(a.data)) == (
            b.timestamp,
            b.arbitration_id,
            bytes(b.data),
        )


def test_another_seed_gives_other_frames(ten_seconds, emulate):
    other = emulate(10.0, seed=7)
    assert [bytes(m.data) for m in other[:3000]] != [bytes(m.data) for m in ten_seconds[:3000]]


def test_fast_mode_cycle_times_equal_the_dbc(ten_seconds):
    frames = frames_from_messages(ten_seconds)
    for message in load_database().messages:
        t = frames.t_ns[frames.arbitration_id == message.frame_id]
        periods = np.diff(t)
        assert t.size >= 9, message.name
        # float-second timestamps near 2009 resolve ~0.24 us
        np.testing.assert_allclose(periods, cycle_time_ns(message), atol=500, err_msg=message.name)


def test_every_frame_decodes_with_the_dbc_and_counters_roll(ten_seconds):
    decoded = BatchDecoder().decode(frames_from_messages(ten_seconds))
    assert decoded.decoded == len(ten_seconds)
    counter = decoded.messages["TorqueBridge"].signals["Counter"]
    np.testing.assert_array_equal(np.diff(counter) % 16, 1)


def test_k3gn_display_follows_the_vehicle_through_the_protocol(ten_seconds):
    decoded = BatchDecoder().decode(frames_from_messages(ten_seconds)).messages["K3GNDisplay"]
    kmh = decoded.signals["PresentValue"] / 10 ** decoded.signals["DecimalPoint"]
    assert (decoded.signals["CommsStatus"][5:] == 0).all()
    assert 9.0 < kmh[-20:].mean() < 14.0  # the driver holds 12 km/h on the display


def test_k3gn_offline_fault_shows_in_the_comms_status(emulate):
    frames = emulate(4.0, faults=(FaultSpec("k3gn", "offline", 1.0, 3.0),))
    decoded = BatchDecoder().decode(frames_from_messages(frames)).messages["K3GNDisplay"]
    t = (decoded.t_ns - EPOCH_NS) / 1e9
    status = decoded.signals["CommsStatus"]
    assert (status[(t > 1.3) & (t < 2.9)] != 0).all()
    assert (status[t > 3.5] == 0).all()


def test_can_error_frames_and_bus_off_faults(emulate):
    frames = emulate(
        3.0, faults=(FaultSpec("can", "error_frames", 1.0, 1.5), FaultSpec("can", "bus_off", 2.0, 2.5))
    )
    t = np.array([m.timestamp for m in frames]) - EPOCH_NS / 1e9
    errors = np.array([m.is_error_frame for m in frames])
    assert 40 <= errors.sum() <= 51 and (t[errors] >= 1.0).all() and (t[errors] <= 1.5).all()
    assert not ((t > 2.0 + 1e-6) & (t < 2.5 - 1e-6)).any()


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        (FaultSpec("radar", "melted", 0.0, 1.0), "melted"),
        (FaultSpec("can", "sparks", 0.0, 1.0), "sparks"),
        (FaultSpec("k3gn", "asleep", 0.0, 1.0), "asleep"),
    ],
)
def test_unknown_faults_are_refused_before_the_run(fault, message):
    scenario = dataclasses.replace(load_scenario("26kn-15pct-12kmh"), faults=(fault,))
    with can.Bus(interface="virtual", channel="refused") as bus, pytest.raises(ParameterError, match=message):
        Rig(scenario, Publisher(bus, realtime=False))


def test_step_until_sent_stops_once_the_frames_are_sent_error_frames_included() -> None:
    faults = (FaultSpec("can", "error_frames", 0.0, 1.0),)
    scenario = dataclasses.replace(load_scenario("26kn-15pct-12kmh", distance_m=3.0), faults=faults)
    bus = HandOverBus("step-until-sent")
    rig = Rig(scenario, Publisher(bus, realtime=False, epoch_ns=0))
    rig.step_until_sent(0)
    assert rig.t_ns == 0 and len(bus) == 0
    rig.step_until_sent(500)
    sent, t_ns = len(bus), rig.t_ns
    assert sent >= 500 and bus.take().is_error.sum() > 0
    # one step fewer had sent fewer than 500: the step that reached them was the last one
    again = HandOverBus("again")
    replay = Rig(scenario, Publisher(again, realtime=False, epoch_ns=0))
    replay.run_to_end(max_steps=t_ns // replay.run.dt_ns - 1)
    assert len(again) < 500
    rig.step_until_sent(10**9)
    assert rig.done
    for b in (bus, again):
        b.shutdown()


def _truth(t_ns: int, force_n: float, slip: float) -> Truth:
    return Truth(t_ns, 0.0, 1.0, 1.0, 0.0, 0.0, force_n, 0.0, slip, 0.0, False, False)


def test_truth_windows_mean_the_steps_of_each_gate_as_a_direct_sum_does() -> None:
    period, epoch, gate = 100_000_000, 5 * 10**18, 3
    rng = np.random.default_rng(7)
    t = np.arange(1, 2_001) * 1_000_000  # 2 s of 1 ms steps: 20 windows
    force = rng.normal(9_000.0, 500.0, t.size)
    slip = rng.uniform(0.0, 0.3, t.size)
    slip[[5, 950]] = np.nan  # a non-finite slip counts as 0
    windows = TruthWindows(period, epoch)
    for k in range(t.size):
        windows.add(_truth(int(t[k]), float(force[k]), float(slip[k])))
    ends = [epoch + 1_000_000_000, epoch + 2_100_000_000]  # the last is the window still being summed
    window_of = (epoch + t) // period + 1
    expected_force, expected_slip = [], []
    for end in ends:
        in_gate = (window_of * period > end - gate * period) & (window_of * period <= end)
        expected_force.append(force[in_gate].sum() / in_gate.sum())
        expected_slip.append(np.nan_to_num(slip[in_gate]).sum() / in_gate.sum())
    assert windows.mean_force_n(ends, gate) == pytest.approx(np.mean(expected_force), rel=1e-12)
    assert windows.mean_slip(ends, gate) == pytest.approx(np.mean(expected_slip), rel=1e-12)
    assert len(windows.all_sums()) == 21 and len(windows.sums) == 20  # 0.001-2.000 s: 21 windows
    assert np.isnan(windows.mean_force_n([], gate))
