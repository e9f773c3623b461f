"""``python -m scenarios.sweep``: the same as ``sea sweep``."""
import sys

from .command import main

sys.exit(main())
