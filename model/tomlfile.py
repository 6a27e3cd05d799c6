"""Reading TOML: the project's own data files, and users' files with one-line errors.

TOML is parsed with :mod:`tomllib` (data only, never evaluated). A user's file that cannot be read,
is not a regular file, is too large, is not UTF-8 or is not TOML raises one :class:`ParameterError`
that names the file's role and path; what the file holds is checked by ``model/schema.py``.
"""

from __future__ import annotations

import os
import stat
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from model.errors import ParameterError

#: largest user TOML file read [bytes]: the shipped files are under 20 kB; 1 MiB leaves room for any
#: hand-written one and keeps a hostile file from filling memory
MAX_USER_TOML_BYTES = 1 << 20


def read_packaged_toml(package: str, name: str) -> dict[str, Any]:
    """The TOML file ``name`` shipped inside ``package``.

    Parameters
    ----------
    package : str
        Package holding the file, e.g. ``"model"``.
    name : str
        Path of the file inside the package, e.g. ``"data/model.toml"``.

    Returns
    -------
    dict
        The parsed TOML.
    """
    return tomllib.loads(resources.files(package).joinpath(name).read_text(encoding="utf-8"))


def read_user_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The TOML file at ``path``, read with one-line errors.

    Only a regular file of at most :data:`MAX_USER_TOML_BYTES` is read (a FIFO, a device such as a
    symlink to ``/dev/zero``, or a directory is refused before reading), and TOML nested so deep that
    the parser recurses without end is refused too.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        Names its role in the errors (e.g. ``"scenario file"``).

    Returns
    -------
    dict
        The parsed TOML.

    Raises
    ------
    ParameterError
        Naming ``what`` and ``path`` when the file cannot be read or is not TOML.
    """
    where = f"{what} {str(path)!r}"
    try:
        text = _read_regular(Path(path), where).decode("utf-8")
    except OSError as exc:
        raise ParameterError(f"{where}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ParameterError(f"{where}: not valid TOML (nested too deeply)") from None


def _read_regular(path: Path, where: str) -> bytes:
    """The bytes of ``path`` if it is a regular file within the size limit (checked on the open file)."""
    kind = _kind(os.stat(path).st_mode)
    if kind:  # checked before opening: opening a FIFO for reading waits for a writer
        raise ParameterError(f"{where}: not a regular file ({kind})")
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    with os.fdopen(fd, "rb") as file:
        status = os.fstat(file.fileno())
        kind = _kind(status.st_mode)
        if kind:  # replaced between the two checks
            raise ParameterError(f"{where}: not a regular file ({kind})")
        data = file.read(MAX_USER_TOML_BYTES + 1)
    if len(data) > MAX_USER_TOML_BYTES:
        raise ParameterError(f"{where}: larger than the limit of {MAX_USER_TOML_BYTES} bytes")
    return data


def _kind(mode: int) -> str:
    """``""`` for a regular file, else what the file is."""
    if stat.S_ISREG(mode):
        return ""
    kinds = {
        stat.S_ISDIR: "a directory",
        stat.S_ISFIFO: "a FIFO",
        stat.S_ISCHR: "a character device",
        stat.S_ISBLK: "a block device",
        stat.S_ISSOCK: "a socket",
    }
    return next((name for test, name in kinds.items() if test(mode)), "not a regular file")
