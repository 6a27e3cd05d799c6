"""One house style: every public function, method and class of the package has a numpydoc docstring.

numpydoc's own validator (``numpydoc.validate``) checks each public object of ``daq``, ``sensors``,
``bridge`` and ``model``: a summary, known sections in order, every parameter documented with a
description, a Returns (or Yields) section where the code returns a value. Names with a leading
underscore, and modules whose name has one, are private and left out. The fields of pydantic schema
models are documented by their ``Field(description=...)``, so their classes are checked for a summary
only, and so are enumerations, protocol classes and classes that inherit their constructor. Functions wrapped
by a decorator (``functools.cache``) are checked as the function they wrap.

The check reads the source: compiled modules (:mod:`daq.native`) keep no docstrings, so each
package is checked in a process of its own that imports them from their source.

Run ``python tests/style/test_docstrings.py [PACKAGE ...]`` to list what is missing, one line each.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import subprocess
import sys
import typing
from collections.abc import Iterator

import pytest
from numpydoc.validate import validate
from pydantic import BaseModel

PACKAGES = ("model", "sensors", "bridge", "daq")

#: numpydoc's checks that make the house style (the others, e.g. examples or "See Also", are optional)
RULES = frozenset(
    {"GL06", "GL07", "GL08", "SS01", "PR01", "PR02", "PR03", "PR07", "PR10", "RT01", "RT03", "YD01"}
)
#: what a class documented by its fields' descriptions (pydantic) is checked for
SUMMARY_RULES = frozenset({"GL06", "GL07", "GL08", "SS01"})


def _modules(package: str) -> Iterator[str]:
    root = importlib.import_module(package)
    yield package
    for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            yield info.name


def _summary_only(cls: type) -> bool:
    """Pydantic models (fields documented by ``Field``), enumerations, protocol classes, and classes
    whose constructor is inherited (its parameters are documented where it is defined)."""
    if issubclass(cls, (BaseModel, enum.Enum)) or typing.Protocol in cls.__bases__:
        return True
    return not (dataclasses.is_dataclass(cls) or "__init__" in vars(cls) or "__new__" in vars(cls))


def _field_names(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()


def public_objects(package: str) -> Iterator[tuple[str, frozenset[str]]]:
    """Dotted names of the public objects defined in ``package``, with the rules each must pass."""
    for module_name in _modules(package):
        module = importlib.import_module(module_name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
                continue
            if inspect.isfunction(inspect.unwrap(obj)):
                yield f"{module_name}.{name}", RULES
            elif inspect.isclass(obj):
                summary_only = _summary_only(obj)
                yield f"{module_name}.{name}", SUMMARY_RULES if summary_only else RULES
                if summary_only and issubclass(obj, BaseModel):
                    continue
                generated = _field_names(obj)
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or attr in generated:
                        continue
                    if isinstance(member, (staticmethod, classmethod)):
                        member = member.__func__
                    if inspect.isfunction(member) or isinstance(member, property):
                        yield f"{module_name}.{name}.{attr}", RULES


def violations(package: str) -> list[str]:
    """``name: CODE message`` for every rule an object of ``package`` breaks."""
    out = []
    for dotted, rules in public_objects(package):
        for code, message in validate(dotted)["errors"]:
            if code in rules:
                out.append(f"{dotted}: {code} {message}")
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_public_api_has_numpydoc_docstrings(package: str) -> None:
    result = subprocess.run([sys.executable, __file__, package], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    found = [line for line in result.stdout.splitlines() if line]
    assert not found, f"{len(found)} docstring problems in {package}:\n" + "\n".join(found)


def test_the_check_finds_a_missing_parameter(tmp_path, monkeypatch) -> None:
    (tmp_path / "docpkg").mkdir()
    (tmp_path / "docpkg" / "__init__.py").write_text(
        "def speed(distance_m: float, time_s: float) -> float:\n"
        '    """Mean speed.\n\n    Parameters\n    ----------\n    distance_m : float\n'
        '        Distance [m].\n\n    Returns\n    -------\n    float\n        Speed [m/s].\n    """\n'
        "    return distance_m / time_s\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    found = violations("docpkg")
    assert len(found) == 1 and "PR01" in found[0] and "time_s" in found[0]


if __name__ == "__main__":
    from daq.native import prefer_source

    prefer_source()
    problems = [line for package in (sys.argv[1:] or PACKAGES) for line in violations(package)]
    print("\n".join(problems))
    print(f"{len(problems)} docstring problems", file=sys.stderr)
