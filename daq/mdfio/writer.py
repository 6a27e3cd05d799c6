"""A run as ASAM MDF 4.10: raw CAN bus logging, the DBC's decoded signals and the logger's derived channels.

:class:`MdfSink` is a pipeline sink (:class:`daq.pipeline.Sink`): it keeps what the pipeline hands it
and writes the file on :meth:`~MdfSink.close`, so the decoded and derived channels are those of the
analysis itself, decoded once. The file holds

- ``CAN_DataFrame`` (and ``CAN_RemoteFrame``, ``CAN_ErrorFrame`` when there are such frames): the ASAM
  bus logging layout of CANedge and python-can's ``MF4Writer``, so asammdf's bus logging tools
  (``extract_bus_logging``, the GUI's "Bus logging" tab) decode it with any DBC;
- one channel group per DBC message (group name = message name, channels = its signals, DBC units);
- ``lgp30_windows``: every :class:`daq.records.WindowBatch` column with its unit, the verdict with
  its text table;
- the recording's set-up (calibration, site, scenario, DBC) as attachments (:mod:`daq.mdfio.setup`).

Times: the header's start is the first frame's whole second (UTC); each record's time is float64
seconds from it, computed from integer ns (ns-exact for runs shorter than about 10^6 s).
"""

from __future__ import annotations

import os
from datetime import UTC, datetime

import numpy as np

from bridge.batch_decode import DecodedBatch, DecodedMessage
from bridge.dbc import load_database
from bridge.frames import MAX_CLASSIC_DLC, FrameBatch
from daq.mdfio.library import asammdf
from daq.mdfio.setup import MdfSetup, embed_setup
from daq.pipeline import Sink
from daq.records import VERDICTS, WindowBatch
from model.constants import NS_PER_S

#: name of the derived channel group
WINDOWS_GROUP = "lgp30_windows"
#: unit of each derived column ("" for flags, counts and bit sets); slip is a fraction
WINDOW_UNITS = {
    "distance_m": "m",
    "v_true_mps": "m/s",
    "v_theoretical_mps": "m/s",
    "wheel_omega_radps": "rad/s",
    "k3gn_display": "",
    "hub_torque_nm": "N*m",
    "tractive_force_n": "N",
    "force_valid": "",
    "slip": "1",
    "slip_valid": "",
    "model_force_n": "N",
    "residual_n": "N",
    "variability_pct": "%",
    "predicted_sinkage_m": "m",
    "contact_pressure_pa": "Pa",
    "terrain_pressure_pa": "Pa",
    "sinkage_ok": "",
    "clearance_ok": "",
    "pressure_ok": "",
    "slip_ok": "",
    "verdict": "",
    "measured_verdict": "",
    "faults": "",
}
_FRAME_FIELDS = ("BusChannel", "ID", "IDE", "DLC", "DataLength", "DataBytes", "Dir")


class MdfSink(Sink):
    """Collects a run's frames, decoded messages and windows; :meth:`close` writes ``path`` as MDF 4.10.

    Bus statistics, events and the soil identification are not written (they are in the summary and
    the MCAP), and nothing is written before :meth:`close`.

    Parameters
    ----------
    path : path-like
        The ``.mf4`` to write (replaced if it exists: the caller decides whether it may be).
    bus_channel : int, default 1
        The ``BusChannel`` recorded with each frame (ASAM counts buses from 1).
    setup : MdfSetup or None, default None
        The set-up to embed (None: none).
    """

    def __init__(
        self, path: str | os.PathLike[str], bus_channel: int = 1, setup: MdfSetup | None = None
    ) -> None:
        self.path = os.fspath(path)
        self.bus_channel = bus_channel
        self.setup = setup
        self._frames: list[FrameBatch] = []
        self._decoded: dict[str, list[tuple[DecodedMessage, int]]] = {}
        self._windows: list[WindowBatch] = []
        self._rows = 0

    def write_frames(self, frames: FrameBatch, decoded: DecodedBatch) -> None:
        """Keep a batch of raw frames and its decoded messages.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The raw frames.
        decoded : bridge.batch_decode.DecodedBatch
            Their messages decoded with the DBC.
        """
        self._frames.append(frames)
        for name, message in decoded.messages.items():
            if len(message):
                self._decoded.setdefault(name, []).append((message, self._rows))
        self._rows += len(frames)

    def write_windows(self, windows: WindowBatch) -> None:
        """Keep a batch of logger windows.

        Parameters
        ----------
        windows : WindowBatch
            The windows.
        """
        self._windows.append(windows)

    def close(self) -> None:
        """Write the file (nothing if no frame arrived)."""
        if not self._frames:
            return
        frames = FrameBatch.concat(self._frames)
        decoded = {name: DecodedMessage.concat(parts) for name, parts in self._decoded.items()}
        windows = WindowBatch.concat(self._windows) if self._windows else None
        write_mdf(self.path, frames, decoded, windows, self.bus_channel, self.setup)


def write_mdf(
    path: str | os.PathLike[str],
    frames: FrameBatch,
    decoded: dict[str, DecodedMessage],
    windows: WindowBatch | None,
    bus_channel: int = 1,
    setup: MdfSetup | None = None,
) -> None:
    """Write raw frames, their decoded messages and the logger windows as MDF 4.10.

    Parameters
    ----------
    path : path-like
        The ``.mf4`` to write (replaced if it exists).
    frames : bridge.frames.FrameBatch
        The raw frames, written as ASAM bus logging; at least one.
    decoded : dict of str to bridge.batch_decode.DecodedMessage
        Decoded signals per DBC message name, one channel group each.
    windows : WindowBatch or None
        The logger windows, written as the ``lgp30_windows`` group (none if None or empty).
    bus_channel : int, default 1
        The ``BusChannel`` recorded with each frame (ASAM counts buses from 1).
    setup : MdfSetup or None, default None
        The set-up to embed as attachments (None: none).
    """
    library = asammdf(f"writing {path}")
    MDF, Signal, Source = library.MDF, library.Signal, library.Source

    start_ns = int(frames.t_ns.min()) // NS_PER_S * NS_PER_S

    def seconds(t_ns: np.ndarray) -> np.ndarray:
        return (np.asarray(t_ns, np.int64) - start_ns) / NS_PER_S

    bus = Source("CAN1", "CAN1", "lgp30 bus", Source.SOURCE_BUS, Source.BUS_TYPE_CAN)
    mdf = MDF(version="4.10")
    mdf.header.start_time = datetime.fromtimestamp(start_ns // NS_PER_S, UTC)
    mdf.header.comment = "lgp30-daq: raw CAN bus logging, DBC-decoded signals and derived windows" + (
        "; the recording's set-up is attached" if setup is not None else ""
    )
    if setup is not None:
        embed_setup(mdf, setup)
    for kind, rows in (
        ("CAN_DataFrame", ~frames.is_remote & ~frames.is_error),
        ("CAN_RemoteFrame", frames.is_remote),
        ("CAN_ErrorFrame", frames.is_error & ~frames.is_remote),
    ):
        if rows.any():
            part = frames.select(rows)
            samples = _bus_records(kind, part, bus_channel)
            mdf.append(
                Signal(samples, seconds(part.t_ns), name=kind, source=bus), acq_name="CAN1", acq_source=bus
            )
    db = load_database()
    for name, message in decoded.items():
        dbc = {s.name: s for s in db.get_message_by_name(name).signals}
        source = Source(name, "CAN1", f"{name} decoded with the DBC", Source.SOURCE_BUS, Source.BUS_TYPE_CAN)
        signals = [
            Signal(
                values,
                seconds(message.t_ns),
                unit=dbc[signal].unit or "",
                name=signal,
                source=source,
                conversion=_text_table(dbc[signal].choices or {}),
            )
            for signal, values in message.signals.items()
        ]
        mdf.append(signals, acq_name=name, acq_source=source, comment=f"{name} decoded with the DBC")
    if windows is not None and len(windows):
        mdf.append(
            _window_signals(windows, seconds(windows.t_ns), Signal),
            acq_name=WINDOWS_GROUP,
            comment="lgp30 logger windows: tractive force, slip, model comparison, verdict",
        )
    mdf.save(os.fspath(path), overwrite=True)
    mdf.close()


def _bus_records(kind: str, frames: FrameBatch, bus_channel: int) -> np.ndarray:
    """The ASAM bus logging structure of ``kind`` for ``frames`` (classic CAN: 8 data bytes)."""
    fields = (
        _FRAME_FIELDS if kind != "CAN_RemoteFrame" else tuple(f for f in _FRAME_FIELDS if f != "DataBytes")
    )
    dtypes = {"ID": np.dtype("<u4"), "DataBytes": np.dtype((np.uint8, (MAX_CLASSIC_DLC,)))}
    records = np.zeros(len(frames), [(f"{kind}.{f}", dtypes.get(f, np.dtype(np.uint8))) for f in fields])
    values = {
        "BusChannel": bus_channel,
        "ID": frames.arbitration_id,
        "IDE": frames.is_extended,
        "DLC": frames.dlc,
        "DataLength": np.where(frames.is_remote, 0, np.minimum(frames.dlc, MAX_CLASSIC_DLC)),
        "DataBytes": frames.data,
        "Dir": 0,  # received
    }
    for field in fields:
        records[f"{kind}.{field}"] = values[field]
    return records


def _window_signals(windows: WindowBatch, timestamps: np.ndarray, signal_class: type) -> list:
    """One asammdf ``Signal`` per derived column (not ``t_ns``, the time itself), with its unit."""
    verdict_text = _text_table(dict(enumerate(VERDICTS)))
    signals = []
    for column in WindowBatch.column_names():
        if column == "t_ns":
            continue
        values = np.asarray(getattr(windows, column))
        values = values.astype(np.uint8) if values.dtype == bool else values
        conversion = verdict_text if column in ("verdict", "measured_verdict") else None
        signals.append(
            signal_class(values, timestamps, unit=WINDOW_UNITS[column], name=column, conversion=conversion)
        )
    return signals


def _text_table(choices: dict[int, object]) -> dict[str, object] | None:
    """An asammdf value-to-text conversion for ``choices`` (a DBC value table); None if there are none."""
    if not choices:
        return None
    items = sorted(choices.items())
    return {f"val_{i}": value for i, (value, _) in enumerate(items)} | {
        f"text_{i}": str(text).encode() for i, (_, text) in enumerate(items)
    }
