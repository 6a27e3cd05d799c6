"""Adapters from the pipeline's :class:`daq.pipeline.Sink` calls to the Rerun dashboard and MCAP."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from bridge.batch_decode import DecodedBatch
from bridge.busload import frame_bits
from bridge.dbc import bitrate
from bridge.frames import BusStatistics, FrameBatch
from daq.records import WindowBatch

if TYPE_CHECKING:
    from daq.dashboard import Dashboard

_BITS_PER_DLC = np.array([frame_bits(d) for d in range(9)], np.int64)


class DashboardSink:
    """Feeds a :class:`Dashboard`: windows, the 1 kHz bridge signal, bus statistics and bus load.

    Times on the dashboard's ``sim_time`` timeline start at the run's first frame.
    """

    def __init__(self, dashboard: Dashboard) -> None:
        self.dashboard = dashboard
        self._t0: int | None = None
        self._bits = 0
        self._last_stats_t: int | None = None
        self._bitrate = bitrate()

    def _rel(self, t_ns: np.ndarray) -> np.ndarray:
        return t_ns - (self._t0 or 0)

    def write_frames(self, frames: FrameBatch) -> None:
        if len(frames) and self._t0 is None:
            self._t0 = int(frames.t_ns.min())
        self._bits += int(_BITS_PER_DLC[np.minimum(frames.dlc, 8)].sum())

    def write_decoded(self, decoded: DecodedBatch) -> None:
        bridge = decoded.messages.get("TorqueBridge")
        if bridge is not None and len(bridge):
            self.dashboard.log_signal(
                "/signals/bridge_counts", self._rel(bridge.t_ns), bridge.signals["BridgeCounts"]
            )

    def write_windows(self, windows: WindowBatch) -> None:
        self.dashboard.log_windows(dataclasses.replace(windows, t_ns=self._rel(windows.t_ns)))

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        load = None
        if self._last_stats_t is not None and t_ns > self._last_stats_t:
            load = self._bits / ((t_ns - self._last_stats_t) / 1e9) / self._bitrate
        if self._last_stats_t is None or load is not None:
            self._last_stats_t, self._bits = t_ns, 0
        self.dashboard.log_bus_stats(int(self._rel(np.int64(t_ns))), stats, bus_load=load)

    def poll(self) -> None:
        """Nothing to flush: the dashboard streams."""

    def close(self) -> None:
        self.dashboard.close()
