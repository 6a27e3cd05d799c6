"""asammdf, the optional library behind MDF 4 input and output (the extra ``lgp30-daq[mdf]``).

It is optional, as python-can's own MDF support is (``python-can[mf4]``): python-can imports it at
``import can`` whenever it is installed, which costs every ``lgp30`` process about 0.5 s of CPU at
start-up (bench P6) whether it touches an ``.mf4`` or not.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

from model.errors import ParameterError

#: how to get MDF 4 support
INSTALL = "pip install 'lgp30-daq[mdf]'"


def asammdf(purpose: str) -> ModuleType:
    """The asammdf module, or a one-line error saying how to install it.

    Parameters
    ----------
    purpose : str
        What needs it, for the message (e.g. ``"reading run.mf4"``).

    Returns
    -------
    types.ModuleType
        The imported ``asammdf``.

    Raises
    ------
    model.errors.ParameterError
        If asammdf is not installed.
    """
    try:
        return importlib.import_module("asammdf")
    except ImportError:
        raise ParameterError(f"{purpose} needs asammdf, which is not installed: {INSTALL}") from None


@contextmanager
def open_mdf(path: str | os.PathLike[str]) -> Iterator[object]:
    """An MDF file opened with asammdf for reading, closed on leaving the block.

    Parameters
    ----------
    path : path-like
        The MDF file.

    Yields
    ------
    asammdf.MDF
        The open file.

    Raises
    ------
    model.errors.ParameterError
        If asammdf is not installed, or the file is not a readable MDF file (one line, with asammdf's
        reason).
    """
    mdf_class = asammdf(f"reading {path}").MDF
    try:
        mdf = mdf_class(os.fspath(path))
    except Exception as exc:  # asammdf raises anything on a file that is not MDF
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise ParameterError(f"{path}: not a readable MDF file ({detail})") from None
    try:
        yield mdf
    finally:
        mdf.close()
