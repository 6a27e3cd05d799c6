"""The runtime dependencies are what the package imports, and the test extra what only the tests need.

``[project] dependencies`` of pyproject.toml against the third-party imports (``ast``, every
``import``/``from`` statement, lazy ones included) of ``daq``, ``sensors``, ``bridge`` and ``model``;
``[project.optional-dependencies] test`` against those of ``tests`` and ``bench``. Import names map
to distributions through :func:`importlib.metadata.packages_distributions` (``can`` -> python-can,
``serial`` -> pyserial, ``rerun`` and ``rerun_cli`` -> rerun-sdk, ``PIL`` -> pillow, ``tomli_w`` ->
tomli-w); a requirement with extras also brings what those extras require (``dask[distributed]``
-> dask, distributed). The package may import an optional extra's modules besides its runtime
dependencies: ``dask`` is an opt-in feature, imported only when asked for.
"""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("daq", "sensors", "bridge", "model")
TEST_FOLDERS = ("tests", "bench")
_REQUIREMENT = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?")
_EXTRA_MARKER = re.compile(r"""extra\s*==\s*["']([^"']+)["']""")


def canonical(name: str) -> str:
    """A distribution's name as pip compares them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def distributions(requirements: Iterable[str]) -> set[str]:
    """The distributions ``requirements`` name, with those their extras require (installed metadata)."""
    found: set[str] = set()
    for requirement in requirements:
        match = _REQUIREMENT.match(requirement)
        assert match, f"pyproject.toml: cannot read the requirement {requirement!r}"
        name, extras = match[1], {e.strip() for e in (match[2] or "").split(",")} - {""}
        found.add(canonical(name))
        for needed in (importlib.metadata.requires(name) or []) if extras else []:
            marker = _EXTRA_MARKER.search(needed)
            if marker and marker[1] in extras:
                found |= distributions([needed.split(";")[0]])
    return found


def imported(folders: Iterable[Path]) -> dict[str, set[str]]:
    """Top-level modules the ``.py`` files under ``folders`` import absolutely -> the files that do."""
    modules: dict[str, set[str]] = {}
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    modules.setdefault(name.partition(".")[0], set()).add(
                        str(path.relative_to(folder.parent))
                    )
    return modules


def third_party(
    modules: Mapping[str, set[str]], own: set[str], mapping: Mapping[str, list[str]]
) -> dict[str, set[str]]:
    """Distribution (``?module`` when none is installed) -> the files importing it, leaving out the
    standard library and ``own`` modules."""
    found: dict[str, set[str]] = {}
    for module, files in modules.items():
        if module in sys.stdlib_module_names or module in own:
            continue
        for distribution in mapping.get(module, [f"?{module}"]):
            found.setdefault(canonical(distribution), set()).update(files)
    return found


def problems(
    project: Mapping, package_modules: Mapping[str, set[str]], own: set[str], mapping: Mapping[str, list[str]]
) -> list[str]:
    """One line per runtime dependency the package does not import and per distribution the package
    imports that is neither a runtime dependency nor of an optional extra other than ``test``."""
    runtime = {canonical(_REQUIREMENT.match(r)[1]) for r in project.get("dependencies", [])}
    extras = project.get("optional-dependencies", {})
    optional = distributions(r for name, reqs in extras.items() if name != "test" for r in reqs)
    used = third_party(package_modules, own, mapping)
    lines = [
        f"runtime dependency {name} is not imported by the package" for name in sorted(runtime - set(used))
    ]
    lines += [
        f"{name} is imported by {', '.join(sorted(files))} but is not a runtime dependency"
        for name, files in sorted(used.items())
        if name not in runtime | optional
    ]
    return lines


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _local(folders: Iterable[Path]) -> set[str]:
    """Module names a folder provides itself (its files and folders: test helpers, ``bench``)."""
    return {p.stem for folder in folders for p in folder.rglob("*") if p.suffix == ".py" or p.is_dir()}


def test_runtime_dependencies_are_exactly_what_the_package_imports():
    package = imported(ROOT / name for name in PACKAGES)
    mapping = importlib.metadata.packages_distributions()
    assert problems(_project(), package, set(PACKAGES), mapping) == []


def test_what_only_the_tests_import_is_in_the_test_extra():
    folders = [ROOT / name for name in TEST_FOLDERS]
    project = _project()
    allowed = distributions([*project["dependencies"], *project["optional-dependencies"]["test"]])
    own = set(PACKAGES) | _local(folders) | set(TEST_FOLDERS)
    used = third_party(imported(folders), own, importlib.metadata.packages_distributions())
    assert {name: files for name, files in used.items() if name not in allowed} == {}


def test_an_unused_or_undeclared_dependency_is_found(tmp_path):
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "a.py").write_text("import numpy\nimport serial.tools\nfrom PIL import Image\n")
    (package / "b.py").write_text("def lazy():\n    import distributed\n    import yaml\n")
    project = {
        "dependencies": ["numpy>=2", "pyserial", "tqdm"],
        "optional-dependencies": {"dask": ["dask[distributed]"], "test": ["pillow"]},
    }
    mapping = {"numpy": ["numpy"], "serial": ["pyserial"], "PIL": ["pillow"], "distributed": ["distributed"]}
    assert problems(project, imported([package]), {"pkg"}, mapping) == [
        "runtime dependency tqdm is not imported by the package",
        "?yaml is imported by pkg/b.py but is not a runtime dependency",
        "pillow is imported by pkg/a.py but is not a runtime dependency",
    ]
