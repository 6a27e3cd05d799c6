"""Pixel statistics of a dashboard screenshot: is there data (coloured pixels) in a region?

The viewer draws its frame, axes, grids and text in greys; data (series, points, curves, state
lanes) is drawn in the dashboard's colours. A region whose fraction of coloured pixels is about zero
shows no data.
"""

from __future__ import annotations

import io
import os

import numpy as np
from PIL import Image

#: A pixel is coloured when its channels differ by at least this much (0-255): greys differ by ~0.
CHROMA_MIN = 60
#: Height of the viewer's top bar as a fraction of the picture (its warning badge is coloured).
TOP_BAR = 0.04
#: Fraction of coloured pixels from which a picture counts as showing data.
DATA_FRACTION = 0.002
#: Width of the viewer's sources panel as a fraction of the picture: shown on its welcome screen (while
#: it has no recording yet), with the selected source as a blue pill; the dashboard's layout hides it.
SOURCES_PANEL = 0.13

#: A region of a picture as fractions of its width and height: (left, top, right, bottom).
Box = tuple[float, float, float, float]


def load_rgb(png: bytes | str | os.PathLike[str]) -> np.ndarray:
    """The picture as an (height, width, 3) uint8 array.

    Parameters
    ----------
    png : bytes or str or os.PathLike
        The PNG's bytes, or its file.

    Returns
    -------
    numpy.ndarray
        The RGB pixels, shape (height, width, 3), dtype uint8.
    """
    source = io.BytesIO(png) if isinstance(png, bytes) else png
    with Image.open(source) as image:
        return np.asarray(image.convert("RGB"))


def coloured_fraction(rgb: np.ndarray, box: Box) -> float:
    """Fraction of coloured pixels (chroma >= :data:`CHROMA_MIN`) in ``box`` of ``rgb``.

    Parameters
    ----------
    rgb : numpy.ndarray
        RGB pixels, shape (height, width, 3).
    box : tuple of (float, float, float, float)
        The region as fractions of the width and height: (left, top, right, bottom).

    Returns
    -------
    float
        The fraction [-].

    Raises
    ------
    ValueError
        If the box holds no pixel.
    """
    height, width = rgb.shape[:2]
    left, top, right, bottom = box
    region = rgb[round(top * height) : round(bottom * height), round(left * width) : round(right * width)]
    if region.size == 0:
        raise ValueError(f"coloured_fraction: box {box} is empty in a {width}x{height} picture")
    chroma = region.max(axis=2).astype(np.int16) - region.min(axis=2)
    return float(np.mean(chroma >= CHROMA_MIN))


def shows_data(png: bytes) -> bool:
    """Whether the picture below the viewer's top bar, right of its sources panel, has data in it
    (not the loading screen, nor the welcome screen it shows before the recording arrives).

    Parameters
    ----------
    png : bytes
        The screenshot's PNG bytes.

    Returns
    -------
    bool
        True when at least :data:`DATA_FRACTION` of its pixels are coloured.
    """
    return coloured_fraction(load_rgb(png), (SOURCES_PANEL, TOP_BAR, 1.0, 1.0)) >= DATA_FRACTION
