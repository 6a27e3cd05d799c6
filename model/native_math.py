"""``round`` and ``math.isfinite`` for floats, written so that mypyc compiles them to native code.

Compiled, the rig's step calls Python's ``round`` and ``math.isfinite`` by looking them up in their
modules at each call; these give the same results (tested against them) with mypyc's native float
operations. The module is compiled with the step (``daq.native.COMPILED_MODULES``).
"""

from __future__ import annotations

import math


def round_half_even(x: float) -> int:
    """``round(x)``: the nearest integer, halves to the even one.

    ``x - floor(x)`` is exact for ``|x| >= 1`` and for ``x >= 0`` (Sterbenz's lemma); for
    ``-1 < x < 0`` a rounded difference still compares with 0.5 as the exact one does.

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    int
        ``round(x)``.

    Raises
    ------
    OverflowError
        For an infinite ``x``, as ``round``.
    ValueError
        For a NaN, as ``round``.
    """
    below = math.floor(x)
    rest = x - below
    if rest > 0.5 or (rest == 0.5 and below % 2 == 1):
        return below + 1
    return below


def is_finite(x: float) -> bool:
    """``math.isfinite(x)``: neither infinite nor NaN.

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    bool
        Whether ``x`` is finite.
    """
    return not (math.isinf(x) or math.isnan(x))
