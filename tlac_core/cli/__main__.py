"""``python -m tlac_core.cli``."""

import sys

from tlac_core.cli import main

sys.exit(main())
