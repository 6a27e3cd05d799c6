"""The logger, the recordings and the ``lgp30`` command line."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lgp30-daq")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"
