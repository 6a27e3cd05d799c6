"""ROS 2 message definitions (``.msg`` texts) of the recordings, shipped as package data.

A type ``pkg/msg/Name`` lives in the file ``pkg.Name.msg`` of this package: the CAN frame
(``can_msgs/msg/Frame`` with its ``std_msgs``/``builtin_interfaces`` dependencies) and the
logger's derived messages (``lgp30_msgs/msg/*``).
"""

from __future__ import annotations

from importlib.resources import files

from model.errors import ParameterError


def definition_text(type_name: str) -> str:
    """The ``.msg`` text of a message type, without its dependencies.

    Parameters
    ----------
    type_name : str
        Message type, ``pkg/msg/Name`` or ``pkg/Name``.

    Returns
    -------
    str
        The definition, as shipped in ``daq/msg/pkg.Name.msg``.

    Raises
    ------
    model.errors.ParameterError
        If the package has no definition of ``type_name``.
    """
    package, _, name = type_name.replace("/msg/", "/").partition("/")
    resource = files(__name__) / f"{package}.{name}.msg"
    if not name or not resource.is_file():
        raise ParameterError(f"message type {type_name!r} has no definition in daq/msg")
    return resource.read_text(encoding="utf-8")
