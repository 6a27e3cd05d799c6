"""Value records (model.record): what the rig's truths and readings offer in place of named tuples."""

from __future__ import annotations

import pickle

import pytest

from daq import native
from model.plant.truth import Truth
from sensors.pulses import PulseSample
from sensors.torque import TorqueBridgeReading


def _truth(**changes: object) -> Truth:
    fields = dict(
        t_ns=1_000_000,
        position_m=0.5,
        speed_true_mps=3.3,
        wheel_omega_radps=6.0,
        wheel_angle_rad=1.25,
        hub_torque_nm=4000.0,
        tractive_force_n=9000.0,
        motion_resistance_n=2500.0,
        slip=0.2,
        sinkage_m=0.05,
        stuck=False,
        obstacle=True,
    )
    return Truth(**{**fields, **changes})


def test_fields_come_in_the_declared_order_by_position_and_by_name() -> None:
    truth = _truth()
    assert list(truth.as_dict()) == list(Truth._fields)
    assert Truth._fields[:2] == ("t_ns", "position_m") and Truth._fields[-1] == "obstacle"
    assert Truth(*truth.values()) == truth
    assert truth.values() == tuple(truth.as_dict().values())
    assert (truth.t_ns, truth.slip, truth.obstacle) == (1_000_000, 0.2, True)


def test_equal_by_value_hashed_by_value_and_never_equal_to_another_type() -> None:
    assert _truth() == _truth() and hash(_truth()) == hash(_truth())
    assert _truth() != _truth(slip=0.3)
    assert len({_truth(), _truth(), _truth(stuck=True)}) == 2
    assert PulseSample(3, 10.0, 0.1) != (3, 10.0, 0.1)
    assert PulseSample(3, 10.0, 0.1) != TorqueBridgeReading(3, False, False, False, 10.0, 0.1)


def test_repr_names_every_field_and_pickle_round_trips() -> None:
    reading = TorqueBridgeReading(-2, True, False, False, 10.0, 28.5)
    assert repr(reading) == (
        "TorqueBridgeReading(bridge_counts=-2, overrange=True, shunt_cal_active=False, "
        "excitation_fault=False, excitation_sense=10.0, excitation_current=28.5)"
    )
    assert pickle.loads(pickle.dumps(reading)) == reading
    assert pickle.loads(pickle.dumps(_truth())) == _truth()


def test_a_record_takes_no_new_attribute() -> None:
    with pytest.raises(AttributeError):
        _truth().extra = 1  # type: ignore[attr-defined]


@pytest.mark.skipif(
    "model.plant.truth" not in native.compiled_modules(),
    reason="this install is pure Python: Final fields are then refused by the type checker only",
)
def test_a_compiled_record_refuses_to_change_a_field() -> None:
    truth = _truth()
    with pytest.raises(AttributeError, match="not writable"):
        truth.slip = 0.9  # type: ignore[misc]
    assert truth.slip == 0.2
