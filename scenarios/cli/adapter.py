"""The thin argparse adapter every scenario module shares, and the one-line error rule.

A scenario (:class:`scenarios.cli.registry.Scenario`) offers ``NAME``, ``description``,
``add_arguments(parser)``, ``config_from_args(args) -> config`` (which refuses bad
input), ``RUN(config, progress) -> result`` (its ``run_NAME``: numerics, no files) and
``present(result, out, progress) -> summary`` (files, figures, recording).
:func:`execute` is the one way they are put together.  This module knows no scenario
by name: the registry imports it, with no import circle.

Every command ends in one line on stderr when it does not succeed (docs/cli.md):
bad input exit 2, a write error (disk full, read-only, I/O error) or another
failure exit 1, SIGINT exit 130 and SIGTERM exit 143 ("interrupted, nothing
written"); the output directory is staged (:mod:`scenarios.cli.outdir`), so none of
these leaves a part of it.
"""
from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
from pathlib import Path
from typing import Callable

from .common import Progress, UsageError, base_parser

__all__ = ["quiet_swallowed_interrupt", "user_errors", "execute", "run_scenario", "as_command", "terminate", "interrupt_status",
           "WRITE_ERRNOS"]

#: errno values that mean the output could not be written (reported as such, exit 1).
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG, errno.EACCES,
                          errno.EPERM})


def user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean bad input (exit status 2).  Only those of modules already
    imported: an exception of a module never imported cannot have been raised, and a
    rejection must not import MuJoCo or scipy to classify itself (docs/cli.md)."""
    found = [UsageError, FileNotFoundError]
    for module, name in (("learning.dataset", "DatasetError"), ("learning.model_io", "ModelError"),
                         ("controllers.errors", "ControllerError"), ("learning.errors", "ModelStructureError"),
                         ("testbed.model", "ModelError"),
                         ("testbed.payloads", "PayloadError")):
        if module in sys.modules:
            found.append(getattr(sys.modules[module], name))
    return tuple(found)


def execute(module, args: argparse.Namespace, progress: Progress) -> dict:
    """Config from the arguments (bad input refused before any output), the staged out
    dir, the run, the presenter; the out dir appears only when all is written.
    Returns the summary."""
    from .outdir import StagedDir

    config = module.config_from_args(args)
    target = args.out or Path("results") / module.NAME
    with StagedDir(target, overwrite=args.overwrite, what=f"sea run {module.NAME}") as out:
        result = module.RUN(config, progress)
        if _signal_seen:  # a SIGTERM whose KeyboardInterrupt was swallowed (it can land in a finaliser)
            raise KeyboardInterrupt
        summary = module.present(result, out, progress)
        if _signal_seen:
            raise KeyboardInterrupt
    return summary


def as_command(label: str, body: Callable[[], object], *, left: Callable[[], str] = lambda: "nothing written") -> int:
    """Run ``body()`` with SIGTERM as an interrupt and every failure as one line on
    stderr prefixed ``label``; returns the exit status.  ``left()`` says what an
    interrupted or failed write leaves (a sweep: its journal)."""
    global _signal_seen
    _signal_seen = 0
    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        try:
            body()
        except Exception:
            if _signal_seen:  # the interrupt surfaced as another error: an extension's init it broke
                raise KeyboardInterrupt from None
            raise
    except KeyboardInterrupt:
        _forget_interrupt()
        print(f"{label}: interrupted, {left()}", file=sys.stderr)
        return interrupt_status()
    except OSError as exc:
        if isinstance(exc, FileNotFoundError) or exc.errno not in WRITE_ERRNOS:
            return _failure(label, exc)
        from .outdir import final_path

        where = f" {final_path(exc.filename)}" if exc.filename else " output"
        print(f"{label}: error: cannot write{where}: {os.strerror(exc.errno)} ({errno.errorcode[exc.errno]}); "
              f"{left()}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - one line, not a traceback, for any failure
        return _failure(label, exc)
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


def _forget_interrupt() -> None:
    """Tell the interpreter the KeyboardInterrupt was handled.  CPython (3.11) marks a
    KeyboardInterrupt that passes through Python code run from C by ``PyRun_String`` (as
    while some C extensions are imported: the lazy imports of a run) as unhandled even
    when it is caught later, and at exit then kills itself with SIGINT (status -2, not
    130/143; seen here in 3 of 6 interrupts during the imports).  Running an empty
    statement through the same C path clears the mark."""
    try:
        import ctypes

        ctypes.pythonapi.PyRun_SimpleString(b"pass")
    except (ImportError, AttributeError, OSError):  # another interpreter: nothing to clear
        pass


def _failure(label: str, exc: Exception) -> int:
    if isinstance(exc, user_errors()):
        print(f"{label}: error: {exc}", file=sys.stderr)
        return 2
    print(f"{label}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
    return 1


def run_scenario(module, argv: list[str] | None, *, progress: Progress | None = None) -> int:
    """Parse ``argv`` for one scenario and run it, reporting errors as one line."""
    parser = base_parser(module.NAME, module.description)
    module.add_arguments(parser)
    args = parser.parse_args(argv)
    return as_command(f"sea run {module.NAME}", lambda: execute(module, args, progress or Progress(module.NAME)))


_signal_seen = 0


def terminate(signum, frame):
    """SIGTERM as an interrupt: the staged out dir and the atomic writers remove their
    temporary files.  The flag catches the rare interrupt Python ignores (one raised
    inside a finaliser) and tells SIGTERM (143) from SIGINT (130)."""
    global _signal_seen
    _signal_seen = signum
    raise KeyboardInterrupt


def quiet_swallowed_interrupt(unraisable, *, fallback=None) -> None:
    """``sys.unraisablehook`` while the signals are ours: the KeyboardInterrupt that
    ``terminate`` raised inside a finaliser or an import lock's callback is swallowed by
    the interpreter, which would print its traceback beside the one line (seen once in
    30 interrupts 0.5 s into a run); the flag already ends the run as that interrupt, so
    it is not printed.  Anything else goes to ``fallback`` (the interpreter's hook)."""
    if _signal_seen and issubclass(unraisable.exc_type, KeyboardInterrupt):
        return
    (fallback or sys.__unraisablehook__)(unraisable)


def interrupt_status() -> int:
    """The exit status of the interrupt being handled: 143 after SIGTERM, else 130."""
    return 143 if _signal_seen == signal.SIGTERM else 130

