"""The Omron K3GN-NDC-FLK panel meter: F/V conditioner, meter, CompoWay/F and Modbus RTU servers.

See ``docs/k3gn.md``. Model-specific constants (unconfirmed for the K3GN) are in ``k3gn.toml``.
"""

from sensors.k3gn.compowayf import CompowayFServer
from sensors.k3gn.conditioner import FrequencyConditioner
from sensors.k3gn.config import K3GNConfig, load_config
from sensors.k3gn.core import K3GNServices, ProtocolServer
from sensors.k3gn.loopback import LoopbackPort
from sensors.k3gn.meter import Comparators, K3GNMeter
from sensors.k3gn.modbus import ModbusServer


def make_server(services: K3GNServices, protocol: str, unit: int) -> ProtocolServer:
    """The protocol server for ``protocol`` ('compoway' or 'modbus') answering as ``unit``.

    Parameters
    ----------
    services : K3GNServices
        The meter's services the server answers with.
    protocol : str
        'compoway'; anything else gives Modbus RTU.
    unit : int
        The unit (node) number it answers as.

    Returns
    -------
    ProtocolServer
        A :class:`CompowayFServer` or a :class:`ModbusServer`.
    """
    return CompowayFServer(services, unit) if protocol == "compoway" else ModbusServer(services, unit)


__all__ = [
    "Comparators",
    "CompowayFServer",
    "FrequencyConditioner",
    "K3GNConfig",
    "K3GNMeter",
    "K3GNServices",
    "LoopbackPort",
    "ModbusServer",
    "ProtocolServer",
    "load_config",
    "make_server",
]
