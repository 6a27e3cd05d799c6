"""HIL tests need SocketCAN with vcan0: without it every test here is skipped, saying where to run them."""

from __future__ import annotations

import socket

import pytest

SKIP_REASON = "no SocketCAN: run under vcanvm (../shared/tools/vcanvm)"


def _vcan0_available() -> bool:
    try:
        with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as sock:
            sock.bind(("vcan0",))
    except (AttributeError, OSError):
        return False
    return True


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if _vcan0_available():
        return
    here = config.rootpath / "tests" / "hil"
    for item in items:
        if item.path.is_relative_to(here):
            item.add_marker(pytest.mark.skip(reason=SKIP_REASON))
