"""Open python-can buses without hidden configuration, and turn their failures into one clear line.

:func:`open_bus` always passes ``ignore_config=True`` to :func:`can.Bus`, so ``~/.canrc``,
``~/can.conf``, ``/etc/can.conf``, ``can.ini`` and the ``CAN_INTERFACE``/``CAN_CHANNEL``/
``CAN_BITRATE``/``CAN_CONFIG`` environment variables never change what runs. A configuration file
is read only when asked for (:func:`load_bus_config`, the ``--bus-config FILE`` option).
"""

from __future__ import annotations

import errno
from os import PathLike
from pathlib import Path
from typing import Any

import can
import can.util

from bridge.errors import BusError

#: channel of the in-process virtual bus when none is given
DEFAULT_VIRTUAL_CHANNEL = "lgp30"

_ERRNO_HINTS = {
    errno.ENODEV: "no such device (create it, e.g. `ip link add dev vcan0 type vcan`)",
    errno.ENXIO: "no such device",
    errno.ENOENT: "no such device",
    errno.ENETDOWN: "interface is down (`ip link set up <channel>`)",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EAFNOSUPPORT: (
        "SocketCAN is not available on this system (no AF_CAN in the kernel: "
        "`modprobe can_raw vcan`, or use a Linux host or VM with vcan)"
    ),
}


def known_interfaces() -> list[str]:
    """python-can interface names available here (built in and from plugins), sorted.

    Returns
    -------
    list of str
        The interface names.
    """
    return sorted(can.interfaces.VALID_INTERFACES)


def open_bus(
    interface: str = "virtual",
    channel: str | None = None,
    bitrate: int = 500_000,
    **kwargs: Any,
) -> can.BusABC:
    """A python-can bus, configured only by these arguments.

    Parameters
    ----------
    interface : str
        python-can interface name (``virtual``, ``socketcan``, ``pcan``...).
    channel : str or None
        Interface channel; ``"lgp30"`` for ``virtual`` when None; required for ``socketcan``.
    bitrate : int
        Bit rate [bit/s].
    **kwargs
        Interface-specific options, passed on (``virtual`` preserves the sender's timestamps
        unless ``preserve_timestamps=False``).

    Returns
    -------
    can.BusABC
        The open bus.

    Raises
    ------
    BusError
        Unknown interface, no such device, interface down, permission denied, ...
    """
    config = bus_config(interface, channel, bitrate=bitrate, **kwargs)
    try:
        return can.Bus(**config)
    except Exception as exc:  # drivers raise anything from OSError to NameError; report them all
        raise bus_error(exc, interface, config["channel"]) from exc


def bus_config(interface: str, channel: str | None, **kwargs: Any) -> dict[str, Any]:
    """The keyword arguments of :func:`can.Bus` that :func:`open_bus` passes.

    Parameters
    ----------
    interface : str
        python-can interface name.
    channel : str or None
        Interface channel; ``"lgp30"`` for ``virtual`` when None.
    **kwargs
        Other bus options, passed on.

    Returns
    -------
    dict
        ``interface``, ``channel``, ``ignore_config=True`` and the options (``virtual``:
        ``preserve_timestamps=True`` unless given).

    Raises
    ------
    BusError
        An unknown interface, or a ``socketcan`` bus without a channel.
    """
    if interface not in can.interfaces.VALID_INTERFACES:
        raise BusError(f"unknown interface {interface!r} (known: {', '.join(known_interfaces())})")
    if interface == "virtual":
        channel = DEFAULT_VIRTUAL_CHANNEL if channel is None else channel
        kwargs.setdefault("preserve_timestamps", True)
    elif interface == "socketcan" and not channel:
        raise BusError("interface 'socketcan' needs a channel, e.g. -c vcan0")
    return {**kwargs, "interface": interface, "channel": channel, "ignore_config": True}


def bus_error(exc: BaseException, interface: str, channel: str | None, action: str = "open") -> BusError:
    """A one-line BusError: ``exc`` raised by ``interface``/``channel`` on ``action``, errno explained.

    Parameters
    ----------
    exc : BaseException
        What the driver raised; the first errno along its cause/context chain is explained.
    interface : str
        python-can interface name.
    channel : str or None
        Interface channel, if any.
    action : str
        What failed, such as "open" or "send".

    Returns
    -------
    BusError
        The error, not raised.
    """
    where = f"{interface} channel {channel!r}" if channel is not None else interface
    code = _errno_of(exc)
    reason = _ERRNO_HINTS.get(code) if code is not None else None
    detail = " ".join(str(exc).split()) or type(exc).__name__
    if reason is None:
        return BusError(f"cannot {action} {where}: {detail}")
    return BusError(f"cannot {action} {where}: {reason} [{detail}]")


def _errno_of(exc: BaseException) -> int | None:
    """The first errno along ``exc``'s cause/context chain (python-can wraps OSError)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        code = current.errno if isinstance(current, OSError) else getattr(current, "error_code", None)
        if isinstance(code, int):
            return code
        current = current.__cause__ or current.__context__
    return None


def load_bus_config(path: str | PathLike[str], section: str = "default") -> dict[str, Any]:
    """Options from a python-can configuration file's ``[section]`` (values cast like python-can).

    Only called when the user names the file.

    Parameters
    ----------
    path : str or os.PathLike
        The configuration file.
    section : str
        Its section to read.

    Returns
    -------
    dict of str to Any
        The options, for :func:`open_bus`.

    Raises
    ------
    BusError
        If the file does not exist or lacks the section (or it is empty).
    """
    if not Path(path).is_file():
        raise BusError(f"bus config file {str(path)!r} does not exist")
    raw = can.util.load_file_config(path, section)
    if not raw:
        raise BusError(f"bus config file {str(path)!r} has no [{section}] section or it is empty")
    return {key: can.util.cast_from_string(value) for key, value in raw.items()}
