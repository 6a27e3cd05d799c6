"""The ``lgp30`` command as the tests start it, in whatever environment the package is installed."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


def lgp30_command() -> list[str]:
    """The console script installed beside this interpreter, else ``python -m daq`` (same code).

    Only the interpreter's own ``bin`` directory is searched, so another environment's ``lgp30`` on
    ``PATH`` is never picked up.
    """
    script = shutil.which("lgp30", path=str(Path(sys.executable).parent))
    return [script] if script else [sys.executable, "-m", "daq"]


#: the command line prefix of every subprocess test
LGP30 = lgp30_command()
