"""Which modules of the rig's physics step run compiled (mypyc, built by ``setup.py``), and running without.

The compiled modules are built from the same source, so compiled or not the rig makes the same
frames bit for bit (``tests/daq/test_native.py``); compiled, it takes about a third of the CPU. A module is
compiled when its extension module lies beside its source, as Python's import then loads it. In a
source tree installed with ``pip install -e .`` the extension modules are built into the tree; after
an edit of one of these modules they are stale until the next ``pip install -e .``
(:func:`stale_modules`; the test suite refuses to run on them). With ``LGP30_PURE_PYTHON=1`` in the
environment the ``lgp30`` command imports them from their source (:func:`apply_environment`), to
compare or to read a traceback through them.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import sys
from pathlib import Path

#: the modules compiled at install, by import name (``setup.py`` reads this literal). The build sees
#: no third-party package (pip's isolated build), so their types are Any to mypyc: a class of these
#: modules must not inherit from one (``bridge.handover.HandOverBus``, a ``can.BusABC``, stays Python)
COMPILED_MODULES = (
    "bridge.codec",
    "bridge.frame_store",
    "bridge.publisher",
    "bridge.rig",
    "model.native_math",
    "model.plant.config",
    "model.plant.driver",
    "model.plant.drivetrain",
    "model.plant.field_run",
    "model.plant.soil",
    "model.plant.terrain_field",
    "model.plant.truth",
    "model.record",
    "sensors.k3gn.codes",
    "sensors.k3gn.compowayf",
    "sensors.k3gn.conditioner",
    "sensors.k3gn.core",
    "sensors.k3gn.loopback",
    "sensors.k3gn.meter",
    "sensors.k3gn.variables",
    "sensors.noise",
    "sensors.pickup",
    "sensors.pulses",
    "sensors.radar",
    "sensors.torque",
)
#: the environment variable that asks for the source (at install: no compilation)
PURE_PYTHON_ENV = "LGP30_PURE_PYTHON"

#: whether prefer_source() has run in this process
_source_preferred = False


def _source_of(module: str) -> Path:
    """Path of ``module``'s ``.py`` file, found without importing any of its packages."""
    top, *rest = module.split(".")
    spec = importlib.util.find_spec(top)
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"native: package {top!r} not found")
    return Path(spec.submodule_search_locations[0], *rest[:-1], rest[-1] + ".py")


def _extension_of(source: Path) -> Path | None:
    """The extension module that import loads instead of ``source``, if there is one."""
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        candidate = source.with_suffix(suffix)
        if candidate.is_file():
            return candidate
    return None


def compiled_modules() -> list[str]:
    """The modules of :data:`COMPILED_MODULES` that import loads compiled.

    Returns
    -------
    list of str
        Their import names; empty for a pure-Python install.
    """
    return [m for m in COMPILED_MODULES if _extension_of(_source_of(m)) is not None]


def stale_modules() -> list[str]:
    """The compiled modules whose source changed after they were built.

    Returns
    -------
    list of str
        Their import names (their extension module is older than their ``.py`` file).
    """
    stale = []
    for module in COMPILED_MODULES:
        source = _source_of(module)
        extension = _extension_of(source)
        if extension is not None and extension.stat().st_mtime < source.stat().st_mtime:
            stale.append(module)
    return stale


def build_status() -> str:
    """How the rig's modules run, in a few words for ``lgp30 --version``.

    Returns
    -------
    str
        'compiled (mypyc)', 'pure Python', or how many of them are compiled.
    """
    if _source_preferred:
        return "pure Python (compiled modules set aside)"
    compiled = len(compiled_modules())
    if compiled == len(COMPILED_MODULES):
        return "compiled (mypyc)"
    if compiled == 0:
        return "pure Python"
    return f"{compiled} of {len(COMPILED_MODULES)} rig modules compiled"


def prefer_source() -> None:
    """From now on, import the modules of :data:`COMPILED_MODULES` from their source.

    Call it before any of them is imported (the bench and the tests do so in a process of their
    own, to compare both builds); calling it again does nothing.

    Raises
    ------
    RuntimeError
        If one of them is imported already.
    """
    global _source_preferred
    if _source_preferred:
        return
    loaded = [m for m in COMPILED_MODULES if m in sys.modules]
    if loaded:
        raise RuntimeError(f"native: {', '.join(loaded)} already imported; call prefer_source() first")
    folders = {_source_of(m).parent.resolve() for m in COMPILED_MODULES}
    loaders = [
        (importlib.machinery.SourceFileLoader, importlib.machinery.SOURCE_SUFFIXES),
        (importlib.machinery.SourcelessFileLoader, importlib.machinery.BYTECODE_SUFFIXES),
    ]

    def source_finder(path: str) -> importlib.machinery.FileFinder:
        if Path(path).resolve() not in folders:
            raise ImportError  # any other folder: Python's own finders
        return importlib.machinery.FileFinder(path, *loaders)

    sys.path_hooks.insert(0, source_finder)
    sys.path_importer_cache.clear()
    _source_preferred = True


def apply_environment() -> None:
    """:func:`prefer_source` where ``LGP30_PURE_PYTHON=1`` is set; the ``lgp30`` command calls it first."""
    if os.environ.get(PURE_PYTHON_ENV) == "1":
        prefer_source()
