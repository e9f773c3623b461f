"""The ``sea`` executable: the signal contract from its first instruction (docs/cli.md section 1).

Importing this module (the executable and ``python -m scenarios.cli`` do, a library
user never needs to) makes SIGINT and SIGTERM end the process at once with one line,
``sea: interrupted, nothing written``, and status 130 / 143 while the command's modules
load: nothing has been written yet, and an interrupt raised inside an import would
print a traceback.  :func:`main` then hands the signals to the commands' own handling
(SIGINT a ``KeyboardInterrupt``, SIGTERM one flagged as such), which removes what a run
had staged.  A SIGINT that arrives ignored (a shell's background job) stays ignored.
What precedes this module, the interpreter's own start (about 30 ms here with the
compat editable install the Makefile makes, docs/cli.md section 1), it cannot cover.
"""
import os
import signal

__all__ = ["main"]

_MESSAGE = b"sea: interrupted, nothing written\n"


def _early(signum, frame):
    os.write(2, _MESSAGE)
    os._exit(128 + signum)


_SIGINT_IGNORED = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
if not _SIGINT_IGNORED:
    signal.signal(signal.SIGINT, _early)
signal.signal(signal.SIGTERM, _early)


def handoff() -> None:
    """From here on a signal is an interrupt the running command handles."""
    from .adapter import terminate

    if not _SIGINT_IGNORED:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, terminate)


def main() -> int:
    from .cli import main as cli_main

    handoff()
    return cli_main()
