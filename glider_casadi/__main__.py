"""``python -m glider_casadi``: the ``glider-casadi`` command line."""

import sys

from glider_casadi.cli import main

sys.exit(main())
