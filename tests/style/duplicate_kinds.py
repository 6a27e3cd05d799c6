"""Label the rows of the ``duplicates`` tool (where it is installed): DOC, mix or CODE.

DOC: every line of both sides lies inside docstrings (numpydoc blocks repeated by functions that share
parameters); mix: part docstring, part code; CODE: code alone. Not a test: run
``python tests/style/duplicate_kinds.py`` in the repository; it prints each row with its label and
the count per label.
"""

from __future__ import annotations

import ast
import re
import subprocess
from collections import Counter
from functools import cache
from pathlib import Path

ROW = re.compile(r"D\d+ (\S+?):(\d+)-(\d+) ~ (\S+?):(\d+)-(\d+)")
DOCUMENTED = (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)


@cache
def docstring_lines(path: str) -> frozenset[int]:
    """Line numbers of every docstring in the Python file ``path``."""
    lines: set[int] = set()
    for node in ast.walk(ast.parse(Path(path).read_text(encoding="utf-8"))):
        first = node.body[0] if isinstance(node, DOCUMENTED) and node.body else None
        value = first.value if isinstance(first, ast.Expr) else None
        if isinstance(value, ast.Constant) and isinstance(value.value, str):
            lines.update(range(first.lineno, first.end_lineno + 1))
    return frozenset(lines)


def docstring_share(path: str, first: int, last: int) -> float:
    """Share of the lines ``first..last`` of ``path`` that lie inside docstrings."""
    if not path.endswith(".py"):
        return 0.0
    inside = docstring_lines(path)
    return sum(line in inside for line in range(first, last + 1)) / (last - first + 1)


def label(row: str) -> str | None:
    """DOC, mix or CODE for one row of the tool; None for a line that is not a row."""
    match = ROW.match(row)
    if match is None:
        return None
    a, a0, a1, b, b0, b1 = match.groups()
    shares = docstring_share(a, int(a0), int(a1)), docstring_share(b, int(b0), int(b1))
    if min(shares) >= 0.99:
        return "DOC"
    return "mix" if max(shares) > 0.3 else "CODE"


if __name__ == "__main__":
    rows = subprocess.run(
        ["duplicates", "--most", "200", "--seconds", "200"], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    counts: Counter[str] = Counter()
    for row in rows:
        kind = label(row)
        counts[kind or "-"] += kind is not None
        print(f"{kind or '':4} {row}")
    print(", ".join(f"{kind} {n}" for kind, n in counts.items() if kind != "-"))
