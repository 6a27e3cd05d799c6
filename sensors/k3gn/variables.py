"""The pluggable variable map of the K3GN: CompoWay/F (type, address) and Modbus registers -> names.

The shipped map is the K3HB layout (instruments.md 1.8, [S]), unconfirmed for the K3GN; any other
map can be given in the config file. Cx variable types move 8 hex characters (32 bits) per element,
8x types 4 characters (16 bits) (instruments.md 1.7).
"""

from __future__ import annotations

from dataclasses import dataclass

#: measured values the meter produces (read-only on the wire)
MEASUREMENT_NAMES = ("version", "status", "present_value", "maximum", "minimum")
#: settings a client may write
SETTING_NAMES = ("comparator_high", "comparator_low", "hysteresis", "decimal_point")


def element_width(var_type: int) -> int | None:
    """Hex characters per element of a variable type: 8 for Cx, 4 for 8x, None for others.

    Parameters
    ----------
    var_type : int
        CompoWay/F variable type, such as 0xC0.

    Returns
    -------
    int or None
        8, 4 or None.
    """
    return {0xC: 8, 0x8: 4}.get(var_type >> 4)


@dataclass(frozen=True)
class Variable:
    """One variable: its name, CompoWay/F type and address, access and setting area.

    Parameters
    ----------
    name : str
        The variable's name, such as "present_value".
    var_type : int
        CompoWay/F variable type, Cx or 8x.
    address : int
        Address, 0..0xFFFF.
    writable : bool
        Whether a client may write it.
    area : int
        Setting area: 0 (writable with comms writing on) or 1 (also needs setting area 1).
    """

    name: str
    var_type: int
    address: int
    writable: bool
    area: int

    @property
    def modbus_register(self) -> int:
        """First Modbus register (4-byte mode): type low nibble x 256 + 2 x address [M]."""
        return ((self.var_type & 0x0F) << 8) + 2 * self.address


@dataclass(frozen=True)
class VariableMap:
    """A set of variables; ``confirmed`` says whether the layout is checked for the K3GN.

    Parameters
    ----------
    name : str
        The map's name, such as "K3HB-proxy".
    confirmed : bool
        Whether the layout is checked for the K3GN.
    variables : tuple of Variable
        The variables.
    """

    name: str
    confirmed: bool
    variables: tuple[Variable, ...]

    def by_name(self, name: str) -> Variable:
        """The variable called ``name`` (KeyError if the map has none).

        Parameters
        ----------
        name : str
            The variable's name.

        Returns
        -------
        Variable
            That variable.

        Raises
        ------
        KeyError
            If the map has none.
        """
        for var in self.variables:
            if var.name == name:
                return var
        raise KeyError(name)

    def at(self, var_type: int, address: int) -> Variable | None:
        """The variable at (type, address), or None.

        Parameters
        ----------
        var_type : int
            CompoWay/F variable type.
        address : int
            Address.

        Returns
        -------
        Variable or None
            The variable there, or None.
        """
        for var in self.variables:
            if var.var_type == var_type and var.address == address:
                return var
        return None

    def has_type(self, var_type: int) -> bool:
        """Whether any variable of this type exists.

        Parameters
        ----------
        var_type : int
            CompoWay/F variable type.

        Returns
        -------
        bool
            True if the map has a variable of that type.
        """
        return any(var.var_type == var_type for var in self.variables)

    def at_register(self, register: int) -> Variable | None:
        """The variable whose first Modbus register is ``register``, or None.

        Parameters
        ----------
        register : int
            Modbus register (4-byte mode).

        Returns
        -------
        Variable or None
            The variable starting there, or None.
        """
        for var in self.variables:
            if var.modbus_register == register:
                return var
        return None
