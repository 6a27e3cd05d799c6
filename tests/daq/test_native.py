"""The compiled build (mypyc, daq.native) against the source: the same frames, and what is compiled."""

from __future__ import annotations

import importlib.machinery
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from daq import native

#: one run of the rig with a fault on every target, as a fingerprint of its frames, truths and events
FINGERPRINT = """
import dataclasses, hashlib, json, sys
if sys.argv[1] == "source":
    from daq.native import prefer_source
    prefer_source()
import bridge.rig
from bridge.handover import HandOverBus
from bridge.publisher import Publisher
from model.scenario import FaultSpec, load_scenario

faults = (
    FaultSpec("torque", "saturation", 1.0, 2.0), FaultSpec("radar", "dropout", 2.0, 3.0),
    FaultSpec("pickup", "missing_pulse", 3.0, 4.0), FaultSpec("k3gn", "offline", 4.0, 5.0),
    FaultSpec("k3gn", "garbage", 5.0, 6.0), FaultSpec("can", "error_frames", 6.0, 6.5),
    FaultSpec("can", "bus_off", 7.0, 7.5),
)
scenario = load_scenario(sys.argv[2], distance_m=12.0, plant=sys.argv[3] or None)
scenario = dataclasses.replace(scenario, faults=faults)
bus = HandOverBus("fingerprint")
truths = hashlib.sha256()
rig = bridge.rig.Rig(scenario, Publisher(bus, realtime=False, epoch_ns=0),
                     on_truth=lambda t: truths.update(repr(t.values()).encode()))
rig.run_to_end()
frames = bus.take()
digest = hashlib.sha256()
for column in (frames.t_ns, frames.arbitration_id, frames.is_error, frames.dlc, frames.data):
    digest.update(column.tobytes())
bus.shutdown()
print(json.dumps({"rig": bridge.rig.__file__, "frames": len(frames), "frames_sha": digest.hexdigest(),
                  "truth_sha": truths.hexdigest(), "events": repr(rig.run.events)}))
"""


def _fingerprint(build: str, scenario: str, plant: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", FINGERPRINT, build, scenario, plant],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


@pytest.mark.skipif(
    not native.compiled_modules(), reason="this install is pure Python (no C compiler at install)"
)
@pytest.mark.parametrize(
    ("scenario", "plant"),
    [("26kn-15pct-12kmh", ""), ("34.5kn-0pct-12kmh-drained", ""), ("26kn-15pct-6kmh", "papers-model")],
)
def test_compiled_and_source_make_the_same_frames_truths_and_events(scenario: str, plant: str) -> None:
    compiled, source = _fingerprint("compiled", scenario, plant), _fingerprint("source", scenario, plant)
    assert Path(compiled.pop("rig")).suffix == ".so"
    assert Path(source.pop("rig")).suffix == ".py"
    assert compiled["frames"] > 5_000
    assert compiled == source


def _fake_package(root: Path, built_before_source: bool) -> None:
    """``fakepkg.mod``: a source and an extension module file beside it, the older one first."""
    package = root / "fakepkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    source = package / "mod.py"
    extension = package / f"mod{importlib.machinery.EXTENSION_SUFFIXES[0]}"
    source.write_text("X = 1\n")
    extension.write_bytes(b"")  # never imported: only its presence and age are read
    older, newer = (extension, source) if built_before_source else (source, extension)
    os.utime(older, (1_000_000_000, 1_000_000_000))
    os.utime(newer, (1_000_000_100, 1_000_000_100))


@pytest.mark.parametrize("built_before_source", [False, True])
def test_an_extension_older_than_its_source_is_stale(tmp_path, monkeypatch, built_before_source) -> None:
    _fake_package(tmp_path, built_before_source)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(native, "COMPILED_MODULES", ("fakepkg.mod", "fakepkg.other"))
    (tmp_path / "fakepkg" / "other.py").write_text("Y = 2\n")
    assert native.compiled_modules() == ["fakepkg.mod"]
    assert native.stale_modules() == (["fakepkg.mod"] if built_before_source else [])
    assert native.build_status() == "1 of 2 rig modules compiled"


def test_build_status_names_a_pure_python_install(tmp_path, monkeypatch) -> None:
    (tmp_path / "fakepkg").mkdir()
    (tmp_path / "fakepkg" / "__init__.py").write_text("")
    (tmp_path / "fakepkg" / "mod.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(native, "COMPILED_MODULES", ("fakepkg.mod",))
    assert native.build_status() == "pure Python"


def test_prefer_source_refuses_once_a_module_is_imported() -> None:
    import bridge.rig  # noqa: F401  (the suite's process imports it anyway)

    with pytest.raises(RuntimeError, match=r"bridge\.rig.*already imported"):
        native.prefer_source()


@pytest.mark.parametrize("pure", [False, True])
def test_version_says_how_the_rig_runs(pure: bool) -> None:
    env = {k: v for k, v in os.environ.items() if k != native.PURE_PYTHON_ENV}
    if pure:
        env[native.PURE_PYTHON_ENV] = "1"
    result = subprocess.run(
        [sys.executable, "-m", "daq", "--version"], capture_output=True, text=True, env=env, check=True
    )
    expected = "pure Python (compiled modules set aside)" if pure else native.build_status()
    assert result.stdout.strip().endswith(f"(rig: {expected})")
