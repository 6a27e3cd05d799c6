"""The dashboard in a real browser: ``lgp30 view FILE --serve`` opened in headless Chromium.

The test records a short run, serves it as the README says (``lgp30 view``), takes a screenshot
once the viewer has settled and checks each view of the 'Live' tab for data by its pixels: the data
is drawn in colour, the viewer's frame, grids and text in greys. Needs Chromium (Debian package
``chromium``; ``.ci/run`` installs it); without it the test is skipped with that reason.
"""

from __future__ import annotations

import io
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from daq.dashboard.browser import chromium_executable, screenshot
from daq.dashboard.pixels import Box, coloured_fraction, load_rgb, shows_data

pytestmark = pytest.mark.slow

#: The views of the 'Live' tab as fractions of a 1600x1000 window (row shares 3:4:3 under the tab
#: bar, the middle row 1:2:2, the bottom row in quarters), each inset to its plotting area.
VIEWS: dict[str, Box] = {
    "verdict lanes": (0.02, 0.10, 0.99, 0.32),
    "traction-slip plane": (0.22, 0.38, 0.59, 0.68),
    "tractive force": (0.61, 0.38, 0.99, 0.68),
    "speed": (0.01, 0.74, 0.24, 0.95),
    "slip": (0.26, 0.74, 0.49, 0.95),
    "sinkage": (0.51, 0.74, 0.74, 0.95),
    "pressure": (0.76, 0.74, 0.99, 0.95),
}
#: The read-out is text (greys): it shows data when it has enough dark "ink" on its light ground.
READOUT: Box = (0.005, 0.38, 0.19, 0.68)
#: Least fraction of coloured pixels of a view with data (a blank view has none).
MIN_COLOURED = 0.001


def _ink_fraction(rgb: np.ndarray, box: Box) -> float:
    height, width = rgb.shape[:2]
    left, top, right, bottom = box
    region = rgb[round(top * height) : round(bottom * height), round(left * width) : round(right * width)]
    return float(np.mean(region.mean(axis=2) < 110))


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "daq", *args]


@pytest.fixture(scope="module")
def served_screenshot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if chromium_executable() is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium): the browser test needs it")
    tmp = tmp_path_factory.mktemp("browser")
    mcap = tmp / "run.mcap"
    subprocess.run(
        _cli("run", "--distance", "60", "--record", str(mcap), "--json"),
        check=True,
        capture_output=True,
        timeout=300,
    )
    server = subprocess.Popen(
        _cli("view", str(mcap), "--serve", "--web-port", "0", "--grpc-port", "0"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = _served_url(server)
        out = tmp / "dashboard.png"
        screenshot(url, out, is_ready=shows_data, timeout_s=400.0)
    finally:
        server.send_signal(signal.SIGINT)
        status = server.wait(timeout=60)
    assert status == 0, f"lgp30 view --serve exited with {status} on SIGINT"
    if os.environ.get("LGP30_KEEP_SCREENSHOT"):
        Path(os.environ["LGP30_KEEP_SCREENSHOT"]).write_bytes(out.read_bytes())
    return out


def _served_url(server: subprocess.Popen[str], timeout_s: float = 120.0) -> str:
    """The URL of ``lgp30 view --serve``'s ready line on stderr (read in a thread, with a deadline)."""
    found: list[str] = []
    done = threading.Event()

    def read() -> None:
        assert server.stderr is not None
        for line in server.stderr:
            match = re.search(r"dashboard at (\S+)", line)
            if match:
                found.append(match.group(1))
                break
        done.set()

    threading.Thread(target=read, daemon=True).start()
    if not done.wait(timeout_s) or not found:
        pytest.fail(f"lgp30 view --serve printed no 'dashboard at URL' line in {timeout_s:g} s")
    return found[0]


@pytest.mark.parametrize("view", list(VIEWS))
def test_every_live_view_shows_data(served_screenshot: Path, view: str) -> None:
    rgb = load_rgb(served_screenshot)
    assert rgb.shape[:2] == (1000, 1600)
    fraction = coloured_fraction(rgb, VIEWS[view])
    assert fraction >= MIN_COLOURED, f"view {view!r} looks blank: {fraction:.5f} of its pixels coloured"


def test_the_readout_shows_text(served_screenshot: Path) -> None:
    assert _ink_fraction(load_rgb(served_screenshot), READOUT) >= 0.005


def test_the_pixel_check_tells_a_blank_view_from_one_with_data() -> None:
    """The check itself, on pictures where the truth is known: a grey frame with a grid, with and
    without a coloured line."""
    blank = np.full((100, 200, 3), 250, np.uint8)
    blank[::10, :] = 200  # grid lines
    blank[50:60, 20:80] = 40  # dark text
    drawn = blank.copy()
    drawn[30:32, :] = (31, 119, 180)  # a blue series, 2 px
    whole: Box = (0.0, 0.0, 1.0, 1.0)
    assert coloured_fraction(blank, whole) == 0.0
    assert coloured_fraction(drawn, whole) >= MIN_COLOURED


def test_the_viewers_welcome_screen_is_not_taken_for_data() -> None:
    """Seen under load: the viewer showed its welcome screen (light, with the selected source as a
    blue pill in its sources panel) long enough to settle; the picture must not count as ready."""
    welcome = np.full((1000, 1600, 3), 248, np.uint8)
    welcome[:40, 95:200] = (255, 140, 0)  # the top bar's "Software rasterizer" badge
    welcome[65:85, 8:190] = (30, 110, 230)  # the selected "Welcome to rerun" source
    welcome[130:160, 480:1050] = 20  # its headline, in black
    assert not shows_data(_png(welcome))
    drawn = welcome.copy()
    drawn[600:603, 300:1500] = (31, 119, 180)  # a blue series across a plot
    assert shows_data(_png(drawn))


def _png(rgb: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(rgb).save(out, format="PNG")
    return out.getvalue()
