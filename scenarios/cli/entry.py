"""The ``sea`` executable: the signal contract from its first instruction
(:mod:`scenarios.cli.signals`, docs/cli.md section 1), then the command line."""
from .signals import handoff, install_early

install_early()

__all__ = ["main"]


def main() -> int:
    from .sea import main as cli_main

    handoff()
    return cli_main()
