"""CompoWay/F end codes and response codes (instruments.md 1.6 and 1.9, [V]).

End codes (2 characters, frame level), detection priority on the K3HB:
``FRAMING > PARITY > OVERRUN > FRAME_TOO_LONG > BCC > SUB_ADDRESS > FORMAT > COMMAND``.
Response codes (4 characters, service level): their detection priority (instruments.md 1.9) is the
order of the checks in :class:`sensors.k3gn.core.K3GNServices`.
"""

from __future__ import annotations

from enum import StrEnum


class EndCode(StrEnum):
    """End code of a CompoWay/F response.

    Parameters
    ----------
    value : str
        The code's 2 characters, such as "13" (BCC error).
    """

    NORMAL = "00"
    COMMAND = "0F"  # FINS command error: see the response code
    PARITY = "10"
    FRAMING = "11"
    OVERRUN = "12"
    BCC = "13"
    FORMAT = "14"
    SUB_ADDRESS = "16"
    FRAME_TOO_LONG = "18"


#: line errors a UART reports, in detection priority
LINE_ERRORS = (EndCode.FRAMING, EndCode.PARITY, EndCode.OVERRUN)


class ResponseCode(StrEnum):
    """Response code of a CompoWay/F service (also mapped to Modbus exceptions).

    Parameters
    ----------
    value : str
        The code's 4 characters, such as "1101" (area type error).
    """

    NORMAL = "0000"
    UNSUPPORTED = "0401"
    TOO_LONG = "1001"
    TOO_SHORT = "1002"
    COUNT_MISMATCH = "1003"
    AREA_TYPE = "1101"
    START_ADDRESS = "1103"
    END_ADDRESS = "1104"
    RESPONSE_TOO_LONG = "110B"
    PARAMETER = "1100"
    READ_ONLY = "3003"
    OPERATION = "2203"
