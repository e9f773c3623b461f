"""The signal contract of the ``sea`` executable (docs/cli.md section 1).

:func:`install_early`, the executable's first instruction, makes SIGINT and SIGTERM end
the process at once with one line, ``sea: interrupted, nothing written``, and status
130 / 143 while the command's modules load: nothing has been written yet, and an
interrupt raised inside an import would print a traceback.  :func:`handoff` then gives
the signals to the commands' own handling (a ``KeyboardInterrupt`` flagged with the
signal, ``scenarios.cli.adapter.terminate``: an interrupt that a C extension's module init
turns into ``ImportError: initialization failed`` is still an interrupt), which removes what a run staged.  A
SIGINT that arrives ignored (a shell's background job) stays ignored.  A library user
imports neither.
"""
import os
import signal
import sys

__all__ = ["install_early", "handoff"]

_MESSAGE = b"sea: interrupted, nothing written\n"
_sigint_ignored = False


def _early(signum, frame):
    os.write(2, _MESSAGE)
    os._exit(128 + signum)


def install_early() -> None:
    global _sigint_ignored
    _sigint_ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    if not _sigint_ignored:
        signal.signal(signal.SIGINT, _early)
    signal.signal(signal.SIGTERM, _early)


def handoff() -> None:
    """From here on a signal is an interrupt the running command handles."""
    from .adapter import quiet_swallowed_interrupt, terminate

    sys.unraisablehook = quiet_swallowed_interrupt
    if not _sigint_ignored:  # flagged like SIGTERM: a C extension's init may turn it into ImportError
        signal.signal(signal.SIGINT, terminate)
    signal.signal(signal.SIGTERM, terminate)
