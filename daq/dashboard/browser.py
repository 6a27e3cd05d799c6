"""Screenshots of the web viewer in headless Chromium, driven over the DevTools protocol.

Chromium's one-shot ``--screenshot`` fires on the page's load event, before Rerun's viewer (a
WebAssembly application) has fetched and drawn the data. Here Chromium runs with a DevTools port on
127.0.0.1 and :func:`screenshot` takes pictures until two in a row are the same and no longer the
loading screen: the viewer has settled. The DevTools client is a minimal WebSocket client (RFC 6455)
on the standard library, enough for request/response over loopback.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path

from daq.dashboard.errors import DashboardError

#: Seconds Chromium has to open its DevTools port.
START_TIMEOUT_S = 30.0
#: Command-line switches: headless, software rendering (WebGL through SwiftShader), no network extras.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu-sandbox",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--remote-debugging-address=127.0.0.1",
)


def chromium_executable() -> str | None:
    """Path of Chromium (``chromium``, ``chromium-browser`` or ``google-chrome``), None if absent.

    Returns
    -------
    str or None
        The executable's path.
    """
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class _DevTools:
    """A WebSocket connection to one page target of Chromium's DevTools protocol."""

    def __init__(self, ws_url: str) -> None:
        rest = ws_url.removeprefix("ws://")
        hostport, path = rest.split("/", 1)
        host, port = hostport.rsplit(":", 1)
        self._sock = socket.create_connection((host, int(port)), timeout=60.0)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self._sock.sendall(request.encode())
        response = b""
        while b"\r\n\r\n" not in response:
            chunk = self._sock.recv(4096)
            if not chunk:
                raise DashboardError(f"chromium: DevTools closed the WebSocket handshake at {ws_url}")
            response += chunk
        if b" 101 " not in response.split(b"\r\n", 1)[0]:
            raise DashboardError(f"chromium: DevTools refused the WebSocket: {response.splitlines()[0]!r}")
        self._buffer = response.split(b"\r\n\r\n", 1)[1]
        self._next_id = 0

    def call(self, method: str, **params: object) -> dict:
        """Send a command and return its ``result`` (events in between are skipped)."""
        self._next_id += 1
        self._send(json.dumps({"id": self._next_id, "method": method, "params": params}).encode())
        while True:
            message = json.loads(self._receive())
            if message.get("id") == self._next_id:
                if "error" in message:
                    raise DashboardError(f"chromium: {method} failed: {message['error']}")
                return message.get("result", {})

    def _send(self, payload: bytes) -> None:
        header = bytearray([0x81])  # FIN + text frame
        n = len(payload)
        if n < 126:
            header.append(0x80 | n)
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + n.to_bytes(2, "big")
        else:
            header += bytes([0x80 | 127]) + n.to_bytes(8, "big")
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self._sock.sendall(bytes(header) + mask + masked)

    def _read(self, n: int) -> bytes:
        while len(self._buffer) < n:
            chunk = self._sock.recv(1 << 20)
            if not chunk:
                raise DashboardError("chromium: the DevTools connection closed")
            self._buffer += chunk
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        return data

    def _receive(self) -> bytes:
        """One whole message (fragments joined); server frames are not masked."""
        parts = []
        while True:
            first, second = self._read(2)
            n = second & 0x7F
            if n == 126:
                n = int.from_bytes(self._read(2), "big")
            elif n == 127:
                n = int.from_bytes(self._read(8), "big")
            parts.append(self._read(n))
            if first & 0x80:
                return b"".join(parts)

    def close(self) -> None:
        self._sock.close()


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _page_target(port: int, process: subprocess.Popen[bytes]) -> str:
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise DashboardError(
                f"chromium: exited with status {process.returncode} before its DevTools opened"
            )
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=1.0) as reply:
                pages = [t for t in json.load(reply) if t.get("type") == "page"]
            if pages:
                return str(pages[0]["webSocketDebuggerUrl"])
        except OSError:
            pass
        time.sleep(0.2)
    raise DashboardError(f"chromium: no DevTools on 127.0.0.1:{port} after {START_TIMEOUT_S:g} s")


def screenshot(
    url: str,
    out_png: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (1600, 1000),
    timeout_s: float = 120.0,
    settle_s: float = 3.0,
    is_ready: Callable[[bytes], bool] | None = None,
) -> Path:
    """Open ``url`` in headless Chromium and write a PNG once the page has settled; returns its path.

    The page has settled when pictures ``settle_s`` seconds apart are identical and, if given,
    ``is_ready(png_bytes) -> bool`` says so (e.g. "no longer the loading screen"). After
    ``timeout_s`` seconds the last picture is written anyway (the caller judges it).

    Parameters
    ----------
    url : str
        The page.
    out_png : str or os.PathLike
        The PNG file.
    size : tuple of (int, int), optional
        Width and height of the page [px].
    timeout_s : float, optional
        Longest wait for the page to settle [s].
    settle_s : float, optional
        Time between two pictures [s].
    is_ready : callable, optional
        Whether a picture (PNG bytes) shows the page ready.

    Returns
    -------
    pathlib.Path
        The PNG's path.

    Raises
    ------
    DashboardError
        Without Chromium, or when its DevTools cannot be reached.
    """
    executable = chromium_executable()
    if executable is None:
        raise DashboardError("chromium: not found (Debian: apt-get install -y chromium)")
    port = _free_port()
    # the profile is removed after the whole process group (renderers, crashpad) has ended; a file one of
    # them still wrote while dying is no reason to fail a picture that was taken
    with tempfile.TemporaryDirectory(prefix="lgp30-chromium-", ignore_cleanup_errors=True) as profile:
        command = [executable, *CHROMIUM_FLAGS, f"--remote-debugging-port={port}"]
        command += [f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}", "about:blank"]
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            tools = _DevTools(_page_target(port, process))
            try:
                tools.call(
                    "Emulation.setDeviceMetricsOverride",
                    width=size[0],
                    height=size[1],
                    deviceScaleFactor=1,
                    mobile=False,
                )
                tools.call("Page.navigate", url=url)
                png = _settled(tools, timeout_s, settle_s, is_ready)
            finally:
                tools.close()
        finally:
            _end_group(process)
    path = Path(out_png)
    path.write_bytes(png)
    return path


def _end_group(process: subprocess.Popen) -> None:
    """SIGTERM to Chromium's process group, up to 10 s for it to end, then SIGKILL to what is left."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=10.0)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait()


def _settled(
    tools: _DevTools, timeout_s: float, settle_s: float, is_ready: Callable[[bytes], bool] | None
) -> bytes:
    deadline = time.monotonic() + timeout_s
    previous = b""
    while True:
        time.sleep(settle_s)
        png = base64.b64decode(tools.call("Page.captureScreenshot", format="png")["data"])
        ready = is_ready is None or is_ready(png)
        if (ready and png == previous) or time.monotonic() >= deadline:
            return png
        previous = png
