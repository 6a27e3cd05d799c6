"""ASAM MDF 4 (``.mf4``) CAN bus logging through asammdf: frames in (CANedge, python-can's
``MF4Writer``, asammdf) and recordings out (raw bus logging plus decoded and derived channels)."""

from daq.mdfio.reader import MDF_SUFFIXES, MdfFrames, is_mdf, read_mdf_frames

__all__ = ["MDF_SUFFIXES", "MdfFrames", "is_mdf", "read_mdf_frames"]
