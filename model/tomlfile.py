"""Reading TOML: the project's own data files, and users' files with one-line errors.

TOML is parsed with :mod:`tomllib` (data only, never evaluated). A user's file that cannot be read,
is not UTF-8 or is not TOML raises one :class:`ParameterError` that names the file's role and path.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from model.errors import ParameterError


def read_packaged_toml(package: str, name: str) -> dict[str, Any]:
    """The TOML file ``name`` shipped inside ``package`` (e.g. ``"model"``, ``"data/model.toml"``)."""
    return tomllib.loads(resources.files(package).joinpath(name).read_text(encoding="utf-8"))


def read_user_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The TOML file at ``path``; ``what`` names its role in the errors (e.g. ``"scenario file"``)."""
    where = f"{what} {str(path)!r}"
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"{where}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where}: not valid TOML ({exc})") from None
