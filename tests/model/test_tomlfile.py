"""Users' TOML files: every reader gives the same one-line error, naming the file's role and path."""

from __future__ import annotations

from pathlib import Path

import pytest

from daq.calibration import load_calibration
from model.errors import ParameterError
from model.scenario import load_scenario
from model.tomlfile import read_packaged_toml, read_user_toml
from sensors.config import read_config
from sensors.k3gn.config import load_config

READERS = {
    "calibration file": load_calibration,
    "scenario file": load_scenario,
    "instrument config": read_config,
    "k3gn config": load_config,
}

BAD_FILES = {
    "not UTF-8": (b"load_kn = 26\n\xff\xfe\n", r"not UTF-8 text \(invalid start byte at byte 13\)"),
    "not TOML": (b"[radar\n", r"not valid TOML \(.*line 1"),
}


def _write(tmp_path: Path, content: bytes) -> str:
    path = tmp_path / "user.toml"
    path.write_bytes(content)
    return str(path)


@pytest.mark.parametrize("what", READERS)
@pytest.mark.parametrize("case", BAD_FILES)
def test_a_bad_file_is_one_parameter_error_naming_role_and_path(tmp_path, what, case):
    content, reason = BAD_FILES[case]
    path = _write(tmp_path, content)
    with pytest.raises(ParameterError, match=rf"^{what} '{path}': {reason}") as info:
        READERS[what](path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("what", READERS)
def test_a_missing_file_is_one_parameter_error(tmp_path, what):
    path = str(tmp_path / "absent.toml")
    reason = r"cannot be read \(No such file or directory\)$"
    with pytest.raises(ParameterError, match=rf"^{what} '{path}': {reason}"):
        READERS[what](path)


def test_a_directory_cannot_be_read(tmp_path):
    with pytest.raises(ParameterError, match=r"not a regular file \(a directory\)$"):
        read_user_toml(tmp_path, "scenario file")


def test_a_good_file_and_a_packaged_file_are_tables(tmp_path):
    assert read_user_toml(_write(tmp_path, b"a = 1\n[b]\nc = 'x'\n"), "x") == {"a": 1, "b": {"c": "x"}}
    assert "tyre_model" in read_packaged_toml("model", "data/tyre_model.toml")
