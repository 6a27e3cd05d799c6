"""Shared fixtures of the bus-side tests: the package DBC, a codec, value strategies, leak checks."""

from __future__ import annotations

import can.interfaces.virtual
import pytest
from hypothesis import strategies as st

from bridge.codec import Codec, MessageCodec, SignalLayout
from bridge.dbc import load_database


@pytest.fixture(scope="session")
def db():
    return load_database()


@pytest.fixture(scope="session")
def codec(db):
    return Codec(db)


def _on_grid(layout: SignalLayout) -> st.SearchStrategy[float]:
    return st.integers(layout.raw_min, layout.raw_max).map(lambda raw: raw * layout.scale + layout.offset)


def _in_range(layout: SignalLayout) -> st.SearchStrategy[float]:
    return st.one_of(_on_grid(layout), st.floats(layout.minimum, layout.maximum))


@pytest.fixture(scope="session")
def message_values():
    """``message_values(message_codec)``: strategy of a dict of every signal, values inside the DBC range
    (on the raw grid or between grid points)."""

    def strategy(message: MessageCodec) -> st.SearchStrategy[dict[str, float]]:
        return st.fixed_dictionaries({s.name: _in_range(s) for s in message.signals})

    return strategy


@pytest.fixture(autouse=True)
def no_leaked_virtual_channels():
    """Every test shuts down the virtual buses it opens."""
    before = set(can.interfaces.virtual.channels)
    yield
    leaked = set(can.interfaces.virtual.channels) - before
    assert not leaked, f"virtual CAN channels left open: {sorted(leaked)}"
