"""``python -m cdhr_design.cli``."""

import sys

from . import main

sys.exit(main())
