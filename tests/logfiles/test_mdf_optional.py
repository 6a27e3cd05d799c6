"""MDF 4 support is the optional extra ``lgp30-daq[mdf]``: without asammdf, everything else runs and
an ``.mf4`` in or out is one line saying how to install it, before any work or any file is written."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .conftest import RUN

#: a Python that behaves as an install without asammdf (``import asammdf`` raises ImportError)
WITHOUT_ASAMMDF = (
    "import sys; sys.modules['asammdf'] = None; from daq.cli import main; sys.exit(main(sys.argv[1:]))"
)


def _lgp30_without_asammdf(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", WITHOUT_ASAMMDF, *argv], capture_output=True, text=True, timeout=300
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from daq.cli import main

    out = tmp_path_factory.mktemp("optional") / "run.mf4"
    assert main(["export", str(RUN), "--mf4", str(out)]) == 0
    return out


def test_analyze_of_an_mf4_without_asammdf_says_how_to_install_it(exported):
    done = _lgp30_without_asammdf("analyze", str(exported))
    assert done.returncode == 2
    needs = "needs asammdf, which is not installed: pip install 'lgp30-daq[mdf]'"
    assert done.stderr == f"lgp30 analyze: error: reading {exported} {needs}\n"


def test_export_without_asammdf_fails_before_writing(tmp_path):
    out = tmp_path / "out.mf4"
    done = _lgp30_without_asammdf("export", str(RUN), "--mf4", str(out))
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "needs asammdf" in done.stderr and "lgp30-daq[mdf]" in done.stderr
    assert not out.exists()


def test_the_rest_runs_without_asammdf(tmp_path):
    done = _lgp30_without_asammdf("analyze", str(RUN), "--json")
    assert done.returncode == 0, done.stderr
    assert '"tractive_force_kn_mean"' in done.stdout
