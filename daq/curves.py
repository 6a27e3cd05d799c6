"""The model's traction-slip curve of a site, drawn by the figure and the dashboard."""

from __future__ import annotations

import numpy as np

from daq.comparison import ModelComparison, SiteSetup
from model.parameters import terrain_statistics
from model.predict import traction_curve

#: Slips [-] the curve is evaluated at.
CURVE_SLIPS = np.linspace(0.02, 0.8, 80)


def surveyed_curve(site: SiteSetup) -> tuple[np.ndarray, np.ndarray]:
    """Traction-slip curve of the papers' model on the mean surveyed terrain of the site.

    Parameters
    ----------
    site : daq.comparison.SiteSetup
        The test site.

    Returns
    -------
    slip : numpy.ndarray
        Slips [-] (``CURVE_SLIPS``).
    force_n : numpy.ndarray
        Tractive force at each slip [N].
    """
    contact = ModelComparison(site).contact
    return CURVE_SLIPS, traction_curve(CURVE_SLIPS, terrain_statistics(site.condition).mean, contact)
