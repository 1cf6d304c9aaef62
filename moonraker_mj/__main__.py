"""``python -m moonraker_mj`` is the ``moonraker`` command."""

import sys

from .cli import main

sys.exit(main())
