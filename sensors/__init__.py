"""Emulated instruments: truth of the field run in, what the real instruments emit out."""
