"""Physical and bookkeeping constants shared by the packages (those of the bus are in the DBC).

``model`` imports nothing of ours, so every package may take its constants from here.
"""

from __future__ import annotations

from typing import Final

#: nanoseconds per second: times are integer ns (``t_ns``), durations in code are s
NS_PER_S: Final = 1_000_000_000
#: wheels of the LGP-30, all driven; the vehicle load shares equally between them
WHEELS = 4
#: the scenario used when none is named (the papers' 26 kN, 15 % inflation reduction, 12 km/h run)
DEFAULT_SCENARIO = "26kn-15pct-12kmh"
