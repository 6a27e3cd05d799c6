"""Shared helpers for the K3GN tests: meters driven to a chosen display value, servers, frames."""

from __future__ import annotations

from functools import reduce
from types import SimpleNamespace

import pytest

from sensors.k3gn import K3GNMeter, K3GNServices, load_config
from sensors.k3gn.config import K3GNConfig, config_from_table

STX, ETX = b"\x02", b"\x03"
STEP_NS = 1_000_000  # 1 kHz physics rate


def spec_frame(text: str) -> bytes:
    """STX text ETX BCC with BCC the XOR of text + ETX (instruments.md 1.5), written out here."""
    body = text.encode("ascii") + ETX
    return STX + body + bytes([reduce(lambda a, b: a ^ b, body, 0)])


def input_for(config: K3GNConfig, display_kmh: float) -> float:
    """The input [A] that the two-point scaling maps to ``display_kmh`` (inverse of the scaling)."""
    sc = config.scaling
    return sc.input_1 + (display_kmh - sc.display_1) * (sc.input_2 - sc.input_1) / (
        sc.display_2 - sc.display_1
    )


def drive(meter: K3GNMeter, input_value: float, start_ns: int = 0, duration_ns: int = 300_000_000) -> int:
    """Feed a constant input at 1 kHz from ``start_ns`` for ``duration_ns``; returns the end time."""
    t = start_ns
    while t < start_ns + duration_ns:
        meter.update(t, input_value)
        t += STEP_NS
    return t


@pytest.fixture
def config() -> K3GNConfig:
    return load_config()


@pytest.fixture
def meter(config: K3GNConfig) -> K3GNMeter:
    """Default meter showing 12.3 km/h (PV 123): inside the 10-15 km/h PASS band."""
    m = K3GNMeter(config)
    drive(m, input_for(config, 12.3))
    return m


@pytest.fixture
def services(meter: K3GNMeter) -> K3GNServices:
    return K3GNServices(meter)


def custom_config(**tables: dict) -> K3GNConfig:
    """Shipped configuration with some tables overridden."""
    return config_from_table(tables)


@pytest.fixture
def h() -> SimpleNamespace:
    """The helpers above, for test modules (conftest cannot be imported under importlib mode)."""
    return SimpleNamespace(
        STEP_NS=STEP_NS,
        spec_frame=spec_frame,
        input_for=input_for,
        drive=drive,
        custom_config=custom_config,
    )
