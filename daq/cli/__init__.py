"""The ``lgp30`` command line.

Each subcommand is a module of this package that defines ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``; modules are found at start-up,
so adding a subcommand is adding a file. A module that writes files sets
``WRITES_FILES = True`` and gets the shared ``--force`` option (:mod:`daq.outputs`).
Errors a user can cause are :class:`model.errors.Lgp30Error` and end as one line on
stderr with the error's exit status; interrupts end with status 130.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from daq import __version__
from daq.cli._args import OneLineParser
from model.errors import Lgp30Error


def _subcommands() -> list[ModuleType]:
    modules = []
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            modules.append(importlib.import_module(f"{__name__}.{info.name}"))
    return sorted(modules, key=lambda m: m.NAME)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with one subparser per subcommand module."""
    parser = OneLineParser(
        prog="lgp30",
        description="Virtual instrumentation rig and DAQ for LGP-30 traction tests on peat.",
    )
    parser.add_argument("--version", action="version", version=f"lgp30 {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in _subcommands():
        child = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(child)
        if getattr(module, "WRITES_FILES", False):
            child.add_argument(
                "--force", action="store_true", help="overwrite existing output files (never through a link)"
            )
        child.set_defaults(_run=module.run, _parser=child)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``lgp30``; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (one line, status 2), --help or --version
        return int(exc.code or 0)
    try:
        return int(args._run(args) or 0)
    except Lgp30Error as exc:
        print(f"lgp30 {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"lgp30 {args.command}: error: {exc.strerror}: {exc.filename}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"lgp30 {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
