"""MCAP recordings: ROS 2 CDR channels written in numpy-packed zstd chunks, read back chunk by chunk."""

from daq.mcapio.errors import RecordingError
from daq.mcapio.reader import ReadReport, RecordingReader
from daq.mcapio.writer import Recorder

__all__ = ["ReadReport", "Recorder", "RecordingError", "RecordingReader"]
