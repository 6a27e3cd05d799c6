"""The ``lgp30`` command line.

Each subcommand is a module of this package named after it (``daq/cli/<NAME>.py``) that defines
``NAME``, ``HELP`` (a string literal), ``add_arguments(parser)`` and ``run(args) -> int``; adding a
subcommand is adding such a file. Modules are found by file name and their ``HELP`` is read from
the source, so start-up imports none of them: only the chosen subcommand is imported and only its
parser is built (``lgp30 --help`` and ``--version`` import no subcommand). A module that writes
files sets ``WRITES_FILES = True`` and gets the shared ``--force`` option (:mod:`daq.outputs`).
Errors a user can cause are :class:`model.errors.Lgp30Error` and end as one line on stderr with the
error's exit status; usage errors are one line too (status 2); interrupts end with status 130.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import pkgutil
import sys
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from daq.native import apply_environment
from model.errors import Lgp30Error


@dataclass(frozen=True)
class Subcommand:
    """A subcommand module, imported only when its parser is built or it runs.

    Parameters
    ----------
    NAME : str
        The subcommand's name, that of its module ``daq/cli/<NAME>.py``.
    HELP : str
        Its one-line help, the module's ``HELP`` literal.
    """

    NAME: str
    HELP: str

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Import the module and add its options to its parser (``--force`` where it writes files).

        Parameters
        ----------
        parser : argparse.ArgumentParser
            The subcommand's parser.
        """
        module = importlib.import_module(f"{__name__}.{self.NAME}")
        module.add_arguments(parser)
        if getattr(module, "WRITES_FILES", False):
            parser.add_argument(
                "--force", action="store_true", help="overwrite existing output files (never through a link)"
            )

    def run(self, args: argparse.Namespace) -> int:
        """Import the module and run it.

        Parameters
        ----------
        args : argparse.Namespace
            The parsed command line.

        Returns
        -------
        int
            The module's exit status.
        """
        return importlib.import_module(f"{__name__}.{self.NAME}").run(args)


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit status 2), like Lgp30Error.

    It takes the parameters of :class:`argparse.ArgumentParser`.
    """

    def error(self, message: str) -> NoReturn:
        """Exit with status 2 after one line on stderr: ``PROG: error: MESSAGE`` (no usage text).

        Parameters
        ----------
        message : str
            What is wrong with the command line.
        """
        self.exit(2, f"{self.prog}: error: {message}\n")


def _help_of(path: Path) -> str:
    """The ``HELP = "..."`` string literal of a module's source (without importing it)."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "HELP" for t in node.targets):
            return ast.literal_eval(node.value)
    raise LookupError(f"{path}: a subcommand module needs HELP = '...'")  # pragma: no cover


def _subcommands() -> list[Subcommand]:
    """Every subcommand module of this package (not the ``_``-prefixed helpers), by name."""
    found = [
        Subcommand(info.name, _help_of(Path(info.module_finder.path) / f"{info.name}.py"))
        for info in pkgutil.iter_modules(__path__)
        if not info.name.startswith("_")
    ]
    return sorted(found, key=lambda c: c.NAME)


def _version() -> str:
    from daq import __version__
    from daq.native import build_status

    return f"lgp30 {__version__} (rig: {build_status()})"


class _VersionAction(argparse.Action):
    """``--version``, with the installed version looked up only when asked for."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help="show program's version number and exit")

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        print(_version())  # on stdout, as argparse's own version action
        parser.exit()


def build_parser(commands: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The top-level parser with one subparser per subcommand.

    Parameters
    ----------
    commands : collection of str, optional
        The subcommands whose arguments are added, which imports their modules (all when None).

    Returns
    -------
    argparse.ArgumentParser
        The parser; each subparser's defaults hold its ``run`` and itself.
    """
    parser = OneLineParser(
        prog="lgp30",
        description="Virtual instrumentation rig and DAQ for LGP-30 traction tests on peat.",
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in _subcommands():
        child = sub.add_parser(command.NAME, help=command.HELP, description=command.HELP)
        if commands is None or command.NAME in commands:
            command.add_arguments(child)
        child.set_defaults(_run=command.run, _parser=child)
    return parser


def _chosen(argv: Sequence[str]) -> set[str]:
    """The subcommand named in ``argv``: its first word that is not an option (none: empty)."""
    return {next((a for a in argv if not a.startswith("-")), "")} - {""}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``lgp30``; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The command line without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: the subcommand's; an :class:`~model.errors.Lgp30Error`'s own; 2 for a usage
        error or a file that cannot be opened; 130 on an interrupt; 0 on a broken pipe.
    """
    apply_environment()
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_chosen(argv))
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
