"""``lgp30 view FILE``: open a recording as the dashboard (a native viewer, the web viewer, an .rrd, a PNG).

The recording goes through ``lgp30 analyze`` into the dashboard's .rrd (with its layout), which is
then shown: by default in Rerun's native viewer; with ``--serve`` by Rerun's web viewer on this
machine until Ctrl-C; with ``--save`` only written; with ``--screenshot`` photographed in headless
Chromium (how docs/img/dashboard.png is made).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from daq.cli import analyze
from daq.dashboard.options import DEFAULT_WINDOW_S
from daq.live import stop_on_signals
from daq.outputs import claim
from model.errors import ParameterError

NAME = "view"
HELP = (
    "open a recording as the dashboard: native viewer, --serve (web), --save OUT.rrd or --screenshot OUT.png"
)
WRITES_FILES = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 view``: the input, how it is shown, the addresses and the window.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    analyze.add_input_arguments(parser)
    show = parser.add_mutually_exclusive_group()
    show.add_argument("--serve", action="store_true", help="serve the web viewer on --bind until Ctrl-C")
    show.add_argument("--save", type=Path, default=None, metavar="OUT.rrd", help="only write the dashboard")
    show.add_argument(
        "--screenshot", type=Path, default=None, metavar="OUT.png", help="a picture of it (needs chromium)"
    )
    parser.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDRESS",
        help="address --serve listens on (default 127.0.0.1)",
    )
    parser.add_argument(
        "--web-port", type=int, default=9090, help="web viewer port of --serve (0 = a free one)"
    )
    parser.add_argument("--grpc-port", type=int, default=9876, help="data port of --serve (0 = a free one)")
    parser.add_argument(
        "--rerun-window",
        type=float,
        default=DEFAULT_WINDOW_S,
        metavar="S",
        help=f"length of the plots' trailing time window [s] (default {DEFAULT_WINDOW_S:g})",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 view``: the recording into the dashboard's .rrd, then shown, saved or photographed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    model.errors.ParameterError
        For a native viewer without a display.
    """
    for output in (args.save, args.screenshot):  # claimed before minutes of work, never overwritten silently
        if output is not None:
            claim(output, force=args.force, inputs=[args.file])
    with tempfile.TemporaryDirectory(prefix="lgp30-view-") as scratch:
        rrd = args.save or Path(scratch) / f"{args.file.stem}.rrd"
        _write_dashboard(args, rrd, Path(scratch) / "logged.rrd")
        if args.save is not None:
            print(f"lgp30 view: dashboard written to {rrd} (open it with: rerun {rrd})", file=sys.stderr)
        elif args.serve:
            _serve(rrd, args)
        elif args.screenshot is not None:
            _screenshot(rrd, args.screenshot)
        else:
            _spawn(rrd)
    return 0


def _write_dashboard(args: argparse.Namespace, rrd: Path, logged: Path) -> None:
    """The recording through ``analyze`` with the dashboard saved to ``logged`` (its summary on
    stdout), then compacted into ``rrd`` by ``rerun rrd optimize``: a few large chunks instead of
    one per batch and entity, which a web viewer loads several times faster."""
    from daq.dashboard.errors import DashboardError
    from daq.dashboard.viewer import rerun_executable

    inputs = argparse.Namespace(**vars(args))
    inputs.rerun, inputs.rerun_bind = ["save", str(logged)], "127.0.0.1"
    inputs.record, inputs.plot, inputs.json = None, None, False
    analyze.run(inputs)
    command = [rerun_executable(), "rrd", "optimize", str(logged), "-o", str(rrd)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise DashboardError(
            f"lgp30 view: rerun rrd optimize failed on {logged}: {done.stderr.strip()[-300:]}"
        )


def _serve(rrd: Path, args: argparse.Namespace) -> None:
    from daq.dashboard.viewer import WebViewerServer

    server = WebViewerServer(args.bind, grpc_port=args.grpc_port, web_port=args.web_port, files=(rrd,))
    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            print(f"lgp30 view: dashboard at {server.web_url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
            stop.wait()
    finally:
        server.close()


def _screenshot(rrd: Path, out_png: Path) -> None:
    from daq.dashboard.browser import screenshot
    from daq.dashboard.pixels import shows_data
    from daq.dashboard.viewer import WebViewerServer

    server = WebViewerServer("127.0.0.1", grpc_port=0, web_port=0, files=(rrd,))
    try:
        screenshot(server.web_url, out_png, is_ready=shows_data)
    finally:
        server.close()
    print(f"lgp30 view: screenshot written to {out_png}", file=sys.stderr)


def _spawn(rrd: Path) -> None:
    from daq.dashboard.viewer import has_display, rerun_executable

    if not has_display():
        raise ParameterError(
            "lgp30 view: no display for a native viewer (DISPLAY/WAYLAND_DISPLAY unset); "
            "use --serve (web viewer) or --save OUT.rrd"
        )
    subprocess.run([rerun_executable(), str(rrd)], check=False)
