"""The ``sea`` command: ``sea run SCENARIO``, ``sea reproduce``, ``sea view``, ``sea sweep``
(``python -m scenarios.cli`` is ``scenarios/cli/__main__.py``).

Bad input ends with a one-line message on stderr and exit status 2, never a
traceback; an unexpected failure exits 1 with its message.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .adapter import as_command, interrupt_status, run_scenario
from .common import OneLineParser, UsageError, add_overwrite_argument
from .registry import SCENARIOS, Scenario, scenario, scenario_main

__all__ = ["SCENARIOS", "main", "run_scenario", "scenario_main"]

def load(name: str) -> Scenario:
    """The scenario called ``name`` (its modules imported when used; scenarios.cli.registry)."""
    return scenario(name)


def _view(path: Path, *, web: bool, port: int = 9090) -> int:
    """The Rerun viewer on a recording: a window, or the web viewer bound to this machine
    (never 0.0.0.0) when asked or when there is no display to open a window on; the
    viewer dies with ``sea`` (scenarios.cli.viewer)."""
    from .viewer import check_port, serve, viewer_command

    cmd, env, note = viewer_command(path, web=web, port=port)
    if "--web-viewer" in cmd:
        try:
            check_port(port)
        except UsageError as exc:
            print(f"sea view: error: {exc}", file=sys.stderr)
            return 2
    if note:
        print(note, file=sys.stderr)
    return serve(cmd, env)


def _port(text: str) -> int:
    """A TCP port, 0-65535 (0: any free one), refused by argparse in one line otherwise."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port, 0-65535 (0: any free port)")
    return port


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="sea", description=(
        "Simulated series-elastic actuator testbed: reproduce Haninger & Tomizuka's "
        "identification, classification and impedance experiments."))
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    r = sub.add_parser("run", help="run one scenario", add_help=False)
    r.add_argument("scenario", nargs="?", help=" | ".join(SCENARIOS))
    rp = sub.add_parser("reproduce", help="run every scenario and write REPORT.md")
    rp.add_argument("--out", type=Path, default=Path("results"), help="output directory (default results)")
    rp.add_argument("--quick", action="store_true", help="short runs (CI)")
    rp.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    add_overwrite_argument(rp)
    v = sub.add_parser("view", help="open a scenario's recording.rrd in the Rerun viewer")
    v.add_argument("path", type=Path, help="a scenario output directory or an .rrd file")
    v.add_argument("--web", action="store_true",
                   help="serve the web viewer on 127.0.0.1 (this machine only) instead of opening a window; "
                        "the default when there is no display")
    v.add_argument("--port", type=_port, default=9090,
                   help="the web viewer's HTTP port (default 9090; 0: any free port, printed)")
    sub.add_parser("list", help="list the scenarios")
    sub.add_parser("sweep", help="robustness sweeps of identify + detection on a process pool or Ray "
                                 "('sea sweep --help')", add_help=False)
    ex = sub.add_parser("export", help="write a learned feedforward as JSON and a C header for a real-time controller")
    from .export import add_arguments as add_export_arguments

    add_export_arguments(ex)
    im = sub.add_parser("import", help="turn a CSV or ROS 2 MCAP log of a real rig into a dataset")
    from .import_log import add_arguments as add_import_arguments

    add_import_arguments(im)
    return p


def _run(argv: list[str]) -> int:
    if len(argv) < 1 or argv[0] in ("-h", "--help"):
        print("usage: sea run SCENARIO [--seed N] [--out DIR] [--quick] ...\n\nscenarios: "
              + ", ".join(SCENARIOS) + "\n\n'sea run SCENARIO --help' lists a scenario's options.")
        return 0 if argv else 2
    try:
        module = load(argv[0])
    except UsageError as exc:
        print(f"sea run: error: {exc}", file=sys.stderr)
        return 2
    return run_scenario(module, argv[1:])


def _reproduce(args) -> int:
    def body():
        from ..report.reproduce import reproduce
        reproduce(args.out, quick=args.quick, seed=args.seed, overwrite=args.overwrite)

    return as_command("sea reproduce", body)


def _view_command(args) -> int:
    path = args.path / "recording.rrd" if args.path.is_dir() else args.path
    if not path.is_file():
        print(f"sea view: error: no recording at {str(path)!r}", file=sys.stderr)
        return 2
    return _view(path, web=args.web, port=args.port)


def _export(args) -> int:
    def body():
        from .export import export
        doc = export(args.model, args.out, args.feedforward, overwrite=args.overwrite)
        print(f"sea export: '{doc['name']}' -> {args.out / 'feedforward.json'}, {args.out / 'feedforward.h'}")

    return as_command("sea export", body)


def _import(args) -> int:
    def body():
        from .import_log import import_log
        s = import_log(args.log, args.out, args.mapping, fmt=args.format, gaps=args.gaps, overwrite=args.overwrite)
        print(f"sea import: {sum(s['samples'])} samples in {len(s['files'])} dataset(s) -> {args.out}")

    return as_command("sea import", body)


def _list(args) -> int:
    print("\n".join(SCENARIOS))
    return 0


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(list(sys.argv[1:] if argv is None else argv))
    except KeyboardInterrupt:  # before a command's own handling (while parsing, loading a scenario)
        print("sea: interrupted, nothing written", file=sys.stderr)
        return interrupt_status()


def _main(argv: list[str]) -> int:
    if argv[:1] == ["run"]:  # a scenario parses its own options
        return _run(argv[1:])
    if argv[:1] == ["sweep"]:  # so does a sweep (scenarios/cli/sweep.py)
        from .sweep import main as sweep_main
        return sweep_main(argv[1:])
    p = _parser()
    args = p.parse_args(argv)
    handlers = {"reproduce": _reproduce, "view": _view_command, "export": _export, "import": _import,
                "list": _list}
    if args.command in handlers:
        return handlers[args.command](args)
    p.print_help()
    return 0 if argv else 2
