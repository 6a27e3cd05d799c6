"""Build of lgp30-daq: the modules of the rig's physics step are compiled with mypyc.

The same source runs compiled or interpreted, with the same frames bit for bit; compiled, the rig
takes about a quarter of the CPU (bench P3). The modules are ``daq.native.COMPILED_MODULES``.
Where no C compiler can build them the package installs as pure Python (``lgp30 --version`` says
which).
``LGP30_PURE_PYTHON=1`` installs it as pure Python on purpose, for working on those modules without
rebuilding after each edit.
"""

import ast
import os
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


def compiled_modules() -> list[str]:
    """``daq.native.COMPILED_MODULES``, read from its source (the package is not importable here)."""
    tree = ast.parse(Path(__file__).with_name("daq").joinpath("native.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            getattr(t, "id", None) == "COMPILED_MODULES" for t in node.targets
        ):
            return list(ast.literal_eval(node.value))
    raise RuntimeError("setup.py: daq/native.py has no COMPILED_MODULES")


def compiled_extensions() -> list[Extension]:
    """The mypyc extensions of the compiled modules (runs mypy and generates their C code)."""
    from mypyc.build import mypycify

    paths = [module.replace(".", "/") + ".py" for module in compiled_modules()]
    extensions = mypycify(
        # no mypy cache: a cache left by a run that saw the third-party packages would change the code
        ["--ignore-missing-imports", "--follow-imports=silent", "--cache-dir=/dev/null", *paths],
        group_name="lgp30_native",
        multi_file=True,  # one C file per module rather than one for the whole group
    )
    for extension in extensions:
        extension.optional = True  # no C compiler: the build warns and the package stays pure Python
    return extensions


class BuildCompiled(build_ext):
    """``build_ext`` that runs mypyc when the extensions are built, not each time metadata is asked for."""

    def finalize_options(self) -> None:
        self.distribution.ext_modules = compiled_extensions()
        super().finalize_options()


if os.environ.get("LGP30_PURE_PYTHON") == "1":
    setup()
else:
    setup(
        # a stand-in, so that the build knows it has extensions; BuildCompiled puts mypyc's in its place
        ext_modules=[Extension("lgp30_native__mypyc", sources=[])],
        cmdclass={"build_ext": BuildCompiled},
        options={"build_ext": {"parallel": os.cpu_count() or 1}},  # the extensions side by side
    )
