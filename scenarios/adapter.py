"""The thin argparse adapter every scenario module shares, and the one-line error rule.

A scenario module defines ``NAME``, ``add_arguments(parser)``,
``config_from_args(args) -> config`` (which refuses bad input), ``RUN(config,
progress) -> result`` (its ``run_NAME``: numerics, no files) and ``present(result,
out, progress) -> summary`` (files, figures, recording).  :func:`execute` is the one
way they are put together.  This module knows no scenario by name, so scenario
modules import it and ``scenarios.cli`` imports both, with no import circle.

Bad input ends with a one-line message on stderr and exit status 2, never a
traceback; an unexpected failure exits 1 with its message.
"""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from types import ModuleType

from .common import Progress, UsageError, base_parser, prepare_out_dir

__all__ = ["user_errors", "execute", "run_scenario", "scenario_main"]


def user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean bad input (exit status 2)."""
    import learning
    from controllers import ControllerError
    from testbed import ModelError, PayloadError

    return (UsageError, ModelError, PayloadError, learning.DatasetError, learning.ModelError, ControllerError,
            FileNotFoundError)


def execute(module: ModuleType, args: argparse.Namespace, progress: Progress) -> dict:
    """Config from the arguments (bad input refused before any output), the out dir,
    the run, the presenter; returns the summary."""
    config = module.config_from_args(args)
    out = prepare_out_dir(args.out or Path("results") / module.NAME)
    result = module.RUN(config, progress)
    if _terminated:  # a SIGTERM whose KeyboardInterrupt was swallowed (it can land in a finaliser)
        raise KeyboardInterrupt
    return module.present(result, out, progress)


def run_scenario(module: ModuleType, argv: list[str] | None, *, progress: Progress | None = None) -> int:
    """Parse ``argv`` for one scenario module and run it, reporting errors as one line."""
    parser = base_parser(module.NAME, (module.__doc__ or "").strip().splitlines()[0])
    module.add_arguments(parser)
    args = parser.parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)  # so that files in progress are removed
    try:
        execute(module, args, progress or Progress(module.NAME))
    except KeyboardInterrupt:
        print(f"sea run {module.NAME}: interrupted; files not finished were removed", file=sys.stderr)
        return 130
    except user_errors() as exc:
        print(f"sea run {module.NAME}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - one line, not a traceback, for any failure
        print(f"sea run {module.NAME}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


_terminated = False


def _terminate(signum, frame):
    """SIGTERM as an interrupt: the atomic writers remove their temporary files.  The
    flag catches the rare interrupt Python ignores (one raised inside a finaliser)."""
    global _terminated
    _terminated = True
    raise KeyboardInterrupt


def scenario_main(module_name: str):
    """The ``main(argv)`` of a scenario module, for ``python -m scenarios.NAME``."""
    def main(argv: list[str] | None = None) -> int:
        return run_scenario(sys.modules[module_name], argv)

    return main
