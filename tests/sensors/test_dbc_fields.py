"""Every reading is its DBC message without Counter: same signals (snake_case), inside their ranges."""

from __future__ import annotations

from pathlib import Path

import cantools
import numpy as np
import pytest

from model.record import Record
from sensors.pickup import WheelPickup, WheelPickupParams
from sensors.radar import DopplerRadar, RadarParams
from sensors.torque import TorqueTransducer, TorqueTransducerParams

DBC = cantools.database.load_file(Path(__file__).parents[2] / "bridge" / "lgp30.dbc")


def signal_names(reading: Record) -> dict[str, object]:
    values = reading.as_dict()
    return {"".join(word.capitalize() for word in key.split("_")): value for key, value in values.items()}


@pytest.mark.parametrize("fault", [None, "short_arm", "open_arm"])
def test_readings_encode_strictly_with_the_dbc(make_track, fault: str | None) -> None:
    torque = TorqueTransducer(TorqueTransducerParams.from_config(), np.random.default_rng(0))
    radar = DopplerRadar(RadarParams.from_config(), np.random.default_rng(1))
    pickup = WheelPickup(WheelPickupParams.from_config(), np.random.default_rng(2))
    track = make_track(torque, radar, pickup)
    if fault:
        torque.inject(fault, True)
    frames = track.run(0.5, speed=30 / 3.6, omega=15.0, torque=4000.0)
    readings = {
        "TorqueBridge": frames[-1][1][0],
        "TorqueAmpConfig": torque.read_config(track.t_ns),
        "RadarSpeed": frames[-1][1][1],
        "WheelPickup": frames[-1][1][2],
    }
    for name, reading in readings.items():
        message = DBC.get_message_by_name(name)
        signals = signal_names(reading)
        assert set(signals) | {"Counter"} == {s.name for s in message.signals}
        decoded = DBC.decode_message(name, message.encode({**signals, "Counter": 0}, strict=True))
        for key, value in signals.items():
            assert decoded[key] == pytest.approx(float(value), abs=message.get_signal_by_name(key).scale)
