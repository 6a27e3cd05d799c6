"""The site set-up inside an exported ``.mf4``: the recording's Metadata records and its attachments.

``lgp30 export`` embeds, as MDF 4 attachments (asammdf's ``MDF.attach``):

- :data:`METADATA_ATTACHMENT` (``application/json``): the Metadata records by name, each with its
  ``sha256`` checksum exactly as an MCAP recording holds them (:mod:`daq.mcapio.integrity`), so a
  value changed in the ``.mf4`` reads as ``mismatch`` and an unsealed record as ``unverified``;
- the DBC and the scenario file, under their names and media types (``lgp30.dbc``, ``scenario.toml``).

:func:`read_mdf_setup` reads them back as an :class:`MdfSetup`, which answers ``metadata``,
``metadata_status``, ``metadata_records`` and ``attachments`` as :class:`daq.mcapio.RecordingReader`
does, so the analysis of an exported file uses the recorded set-up and checks it the way it checks
an MCAP's, and an export of an exported file carries the set-up on.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

from daq.mcapio import integrity
from daq.mdfio.library import open_mdf
from model.errors import ParameterError

#: the attachment that holds the Metadata records
METADATA_ATTACHMENT = "lgp30-metadata.json"
_METADATA_MEDIA = "application/json"


@dataclass(frozen=True)
class MdfSetup:
    """A recording's set-up: Metadata records as stored (checksum included) and attachments.

    Parameters
    ----------
    metadata_records : dict
        Metadata records by name, each mapping text to text, checksum key included.
    attachments : dict
        Attachments by name: (media type, data).
    """

    metadata_records: dict[str, dict[str, str]]
    attachments: dict[str, tuple[str, bytes]] = field(default_factory=dict)  # name -> (media, data)

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name, without their checksum (see :attr:`metadata_status`)."""
        return {name: integrity.verified(name, values)[0] for name, values in self.metadata_records.items()}

    @property
    def metadata_status(self) -> dict[str, str]:
        """Each record's checksum status: ``verified``, ``unverified`` or ``mismatch``, by name."""
        return {name: integrity.verified(name, values)[1] for name, values in self.metadata_records.items()}


def embed_setup(mdf: object, setup: MdfSetup) -> None:
    """Attach ``setup`` to an MDF file being written: the records first, then each attachment.

    Parameters
    ----------
    mdf : asammdf.MDF
        The MDF 4 file being written.
    setup : MdfSetup
        The set-up to embed.
    """
    records = json.dumps(setup.metadata_records, ensure_ascii=False, indent=1, sort_keys=True).encode("utf-8")
    mdf.attach(records, file_name=METADATA_ATTACHMENT, mime=_METADATA_MEDIA, comment="lgp30 metadata")
    for name, (media, data) in setup.attachments.items():
        mdf.attach(data, file_name=name, mime=media, comment=f"lgp30 {name}")


def read_mdf_setup(path: str | os.PathLike[str]) -> MdfSetup | None:
    """The set-up an ``lgp30 export`` embedded in an MDF file.

    Parameters
    ----------
    path : str or os.PathLike
        The MDF file.

    Returns
    -------
    MdfSetup or None
        The embedded set-up; None if the file holds none.

    Raises
    ------
    ParameterError
        The file is not MDF, or its :data:`METADATA_ATTACHMENT` is not a JSON object of records
        that map text to text (one line).
    """
    with open_mdf(path) as mdf:
        found = {
            str(attachment.file_name): (attachment.mime, bytes(attachment.extract()))
            for attachment in mdf.attachments
        }
    if METADATA_ATTACHMENT not in found:
        return None
    records = _records(found.pop(METADATA_ATTACHMENT)[1])
    if records is None:
        raise ParameterError(
            f"{path}: the embedded {METADATA_ATTACHMENT} is damaged (not a JSON object of "
            "records mapping text to text)"
        )
    return MdfSetup(records, found)


def _records(data: bytes) -> dict[str, dict[str, str]] | None:
    """The records of :data:`METADATA_ATTACHMENT`'s ``data``; None unless a JSON object of such."""
    try:
        records = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(records, dict) or not all(
        isinstance(values, dict) and all(isinstance(v, str) for v in [*values, *values.values()])
        for values in records.values()
    ):
        return None
    return records
