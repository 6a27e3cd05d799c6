"""Where a dashboard's recording goes: a spawned native viewer or a local web-viewer server.

The SDK's own ``serve_grpc`` listens on every interface (0.0.0.0) with no way to choose, so
``serve`` runs the bundled ``rerun`` executable as ``rerun --serve-web --bind ADDRESS`` and streams
to it over gRPC: the server is reachable only where the user asked (127.0.0.1 by default).
"""

from __future__ import annotations

import ipaddress
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

import rerun as rr
import rerun.blueprint as rrb

from daq.dashboard.errors import DashboardError
from model.errors import ParameterError

#: Seconds a started server has to accept connections before it counts as failed.
SERVER_START_TIMEOUT_S = 15.0

_ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;]*m")


def rerun_executable() -> str:
    """Path of the ``rerun`` executable bundled with rerun-sdk (package ``rerun_cli``), else on PATH.

    Returns
    -------
    str
        The executable's path.

    Raises
    ------
    DashboardError
        If there is none.
    """
    import rerun_cli

    name = "rerun.exe" if sys.platform.startswith("win") else "rerun"
    bundled = Path(rerun_cli.__file__).parent / name
    if bundled.is_file():
        return str(bundled)
    found = shutil.which("rerun")
    if found is None:
        raise DashboardError("rerun: no 'rerun' executable found (install rerun-sdk, which bundles it)")
    return found


def has_display() -> bool:
    """Whether a native viewer window can open: always on macOS/Windows, else DISPLAY or Wayland.

    Returns
    -------
    bool
        True if a window can open.
    """
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return any(os.environ.get(var) for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def spawn_viewer(recording: rr.RecordingStream, blueprint: rrb.Blueprint, *, port: int = 9876) -> None:
    """Start a native viewer (or reuse one listening on ``port``) and stream ``recording`` to it.

    Parameters
    ----------
    recording : rerun.RecordingStream
        The recording to stream.
    blueprint : rerun.blueprint.Blueprint
        The viewer's default layout.
    port : int, optional
        The viewer's TCP port.

    Raises
    ------
    DashboardError
        Without a display to open the viewer on.
    """
    if not has_display():
        raise DashboardError(
            "--rerun spawn: no display to open a viewer on (DISPLAY/WAYLAND_DISPLAY unset); "
            "use --rerun save PATH or --rerun serve"
        )
    rr.spawn(
        port=port,
        connect=True,
        executable_path=rerun_executable(),
        default_blueprint=blueprint,
        recording=recording,
    )


def _check_bind(bind: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address:
    try:
        return ipaddress.ip_address(bind)
    except ValueError:
        raise ParameterError(f"--rerun serve: bind must be an IP address, got {bind!r}") from None


def _free_port(address: str) -> int:
    family = socket.AF_INET6 if ":" in address else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.bind((address, 0))
        return int(sock.getsockname()[1])


class WebViewerServer:
    """A ``rerun --serve-web`` process: a gRPC proxy and a web viewer, both bound to ``bind``.

    ``grpc_url`` is where an SDK streams to, ``web_url`` what a browser opens.

    Parameters
    ----------
    bind : str, optional
        IP address to listen on.
    grpc_port : int, optional
        TCP port of the gRPC proxy (0 = pick a free one).
    web_port : int, optional
        TCP port of the web viewer (0 = pick a free one).
    files : tuple of str or os.PathLike, optional
        Recordings (.rrd) the server loads and serves.

    Raises
    ------
    model.errors.ParameterError
        For a ``bind`` that is not an IP address, or a port outside 0..65535.
    DashboardError
        If the server exits or does not listen within :data:`SERVER_START_TIMEOUT_S`.
    """

    def __init__(
        self,
        bind: str = "127.0.0.1",
        *,
        grpc_port: int = 9876,
        web_port: int = 9090,
        files: tuple[str | os.PathLike[str], ...] = (),
    ) -> None:
        address = _check_bind(bind)
        for name, port in (("grpc_port", grpc_port), ("web_port", web_port)):
            if not 0 <= port <= 65535:
                raise ParameterError(f"--rerun serve: {name} must be in 0..65535, got {port!r}")
        self.bind = bind
        self.grpc_port = grpc_port or _free_port(bind)
        self.web_port = web_port or _free_port(bind)
        host = f"[{bind}]" if address.version == 6 else bind
        if address.is_unspecified:
            host = "127.0.0.1" if address.version == 4 else "[::1]"
        self._connect_host = host.strip("[]")
        self.grpc_url = f"rerun+http://{host}:{self.grpc_port}/proxy"
        self.web_url = f"http://{host}:{self.web_port}/?url={quote(self.grpc_url, safe='')}"
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 - the server's output, closed by close()
        command = [rerun_executable(), "--serve-web", "--bind", bind]
        command += ["--port", str(self.grpc_port), "--web-viewer-port", str(self.web_port)]
        command += [os.fspath(f) for f in files]
        process = subprocess.Popen(
            command, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT
        )
        self._process: subprocess.Popen[bytes] | None = process
        try:
            self._wait_until_listening(process)
        except DashboardError:
            self.close()
            raise

    @property
    def pid(self) -> int | None:
        """Process id of the server, None once closed."""
        return None if self._process is None else self._process.pid

    def _wait_until_listening(self, process: subprocess.Popen[bytes]) -> None:
        deadline = time.monotonic() + SERVER_START_TIMEOUT_S
        while time.monotonic() < deadline:
            if process.poll() is not None:
                raise DashboardError(
                    f"--rerun serve: the rerun server exited with status {process.returncode}: "
                    f"{self._last_log_line()}"
                )
            try:
                with socket.create_connection((self._connect_host, self.grpc_port), timeout=0.2):
                    return
            except OSError:
                time.sleep(0.05)
        raise DashboardError(
            f"--rerun serve: no server listening on {self.bind}:{self.grpc_port} "
            f"after {SERVER_START_TIMEOUT_S:g} s: {self._last_log_line()}"
        )

    def _last_log_line(self) -> str:
        self._log.seek(0)
        text = _ANSI_ESCAPE.sub("", self._log.read().decode(errors="replace"))
        lines = [line.strip() for line in text.splitlines()]
        return next((line for line in reversed(lines) if line), "no output")

    def close(self) -> None:
        """Stop the server (terminate, then kill after 5 s); idempotent."""
        if self._process is None:
            return
        process, self._process = self._process, None
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        self._log.close()
