"""``python -m scenarios.cli``: the same as ``sea`` (the signal contract first, docs/cli.md section 1)."""
from scenarios.cli.signals import install_early

install_early()

import sys  # noqa: E402  (after the signal contract)

from scenarios.cli.sea import main  # noqa: E402
from scenarios.cli.signals import handoff  # noqa: E402

handoff()
sys.exit(main())
