"""``python -m scenarios.sweep``: the same as ``sea sweep``."""
import sys

from ..cli.sweep import main

sys.exit(main())
