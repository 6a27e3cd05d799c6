"""Checksums of the Metadata records: a changed calibration or set-up value is found, not used silently.

Each Metadata record the recorder writes carries ``sha256``: the SHA-256 of a canonical
serialisation of the record's name and its other keys (UTF-8 JSON of ``[name, {key: value}]`` with
the keys sorted, no spaces). Records of older recordings have none: they read as ``unverified``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping

#: the key that holds a Metadata record's checksum
CHECKSUM_KEY = "sha256"
VERIFIED, UNVERIFIED, MISMATCH = "verified", "unverified", "mismatch"


def checksum(name: str, values: Mapping[str, str]) -> str:
    """SHA-256 of the canonical serialisation of a Metadata record.

    Parameters
    ----------
    name : str
        The record's name.
    values : mapping of str to str
        Its keys and values (the checksum key is left out).

    Returns
    -------
    str
        The checksum, hex.
    """
    body = {key: values[key] for key in sorted(values) if key != CHECKSUM_KEY}
    canonical = json.dumps([name, body], ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def sealed(name: str, values: Mapping[str, str]) -> dict[str, str]:
    """A Metadata record's values with their checksum added.

    Parameters
    ----------
    name : str
        The record's name.
    values : mapping of str to str
        Its keys and values.

    Returns
    -------
    dict of str to str
        ``values`` and, under :data:`CHECKSUM_KEY`, their checksum.
    """
    return {**values, CHECKSUM_KEY: checksum(name, values)}


def verified(name: str, values: Mapping[str, str]) -> tuple[dict[str, str], str]:
    """A Metadata record's values checked against their checksum.

    Parameters
    ----------
    name : str
        The record's name.
    values : mapping of str to str
        Its keys and values, with the checksum key if it has one.

    Returns
    -------
    values : dict of str to str
        The values without the checksum key.
    status : str
        ``verified``, ``unverified`` (no checksum) or ``mismatch``.
    """
    plain = {key: value for key, value in values.items() if key != CHECKSUM_KEY}
    if CHECKSUM_KEY not in values:
        return plain, UNVERIFIED
    return plain, VERIFIED if values[CHECKSUM_KEY] == checksum(name, values) else MISMATCH
