"""``python -m daq`` runs the ``lgp30`` command line."""

import sys

from daq.cli import main

sys.exit(main())
