"""Replay of recorded field runs: frames of MCAP recordings or python-can logs back onto a bus."""

from daq.replay.filters import IdFilter, parse_id_filter
from daq.replay.player import check_options, replay
from daq.replay.sources import FrameSource, LogFrames, RecordingFrames, open_frames
from daq.replay.stats import LatenessHistogram, ReplayStats

__all__ = [
    "FrameSource",
    "IdFilter",
    "LatenessHistogram",
    "LogFrames",
    "RecordingFrames",
    "ReplayStats",
    "check_options",
    "open_frames",
    "parse_id_filter",
    "replay",
]
