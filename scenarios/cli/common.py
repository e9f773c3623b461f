"""What every scenario shares: arguments, output files, progress, versions.

Presentation lives here and in the scenario modules; the numerics they call return
data objects.  Every file is written to a temporary name in its directory and
renamed, so an interrupted or failed run leaves no half-written output.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from learning.files import atomic_write

__all__ = ["UsageError", "OneLineParser", "check_seed", "atomic_write", "base_parser", "add_overwrite_argument", "add_allow_large_argument", "prepare_out_dir", "write_json", "save_figure",
           "versions", "Progress", "to_jsonable"]


class UsageError(ValueError):
    """Bad input from the command line: reported as one line, exit status 2."""


def check_seed(seed) -> None:
    """A seed is a non-negative integer (numpy's generators refuse anything else)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise UsageError(f"--seed must be a non-negative integer, got {seed!r}")


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (``PROG: error: ...``, exit 2), like
    every other rejection; the usage is for ``--help``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def base_parser(name: str, description: str) -> argparse.ArgumentParser:
    """Options every scenario takes: --seed, --out, --quick, --model."""
    p = OneLineParser(prog=f"sea run {name}", description=description)
    p.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--out", type=Path, default=None, help=f"output directory (default results/{name})")
    p.add_argument("--quick", action="store_true", help="shorter run for CI and smoke checks")
    p.add_argument("--model", type=Path, default=None,
                   help="MJCF scene file (default models/scene.xml, which includes models/actuator.xml)")
    add_overwrite_argument(p)
    return p


def add_allow_large_argument(p: argparse.ArgumentParser) -> None:
    """--allow-large: run past the size limits of scenarios.cli.estimate (docs/cli.md)."""
    p.add_argument("--allow-large", action="store_true",
                   help="run even when the estimated time or memory is past the limit (10 min, 2 GB or half "
                        "the RAM; docs/cli.md)")


def add_overwrite_argument(p: argparse.ArgumentParser) -> None:
    """--overwrite: replace a previous run's output directory whole (docs/cli.md)."""
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing output directory of a previous sea run whole (default: refuse a "
                        "non-empty --out)")


def prepare_out_dir(path: Path | str) -> Path:
    """Create ``path`` if needed and check that files can be written there."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-check-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"cannot write to output directory {str(p)!r}: {exc.strerror or exc}") from None
    return p


def to_jsonable(obj: Any) -> Any:
    """numpy scalars/arrays and dataclass-like values to plain JSON types."""
    import numpy as np  # here, not above: `sea --help` and a rejection of bad input need no numpy

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: Path, obj: Any) -> Path:
    """Atomic, indented JSON (NaN/inf become null)."""
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n"
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text))


def save_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight"))
    finally:
        plt.close(fig)


def versions() -> dict[str, str]:
    """Versions of the packages a result depends on."""
    out = {"python": sys.version.split()[0]}
    for name in ("sea-testbed", "mujoco", "numpy", "scipy", "matplotlib", "rerun-sdk"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


class Progress:
    """Progress on a terminal (stderr), silent in CI or when piped."""

    def __init__(self, label: str, enabled: bool | None = None):
        if enabled is None:
            enabled = sys.stderr.isatty() and not os.environ.get("CI")
        self.enabled = enabled
        self.label = label
        self._t0 = time.perf_counter()
        self._last = -1.0

    def __call__(self, fraction: float) -> None:
        if not self.enabled or (fraction - self._last < 0.05 and fraction < 1.0):
            return
        self._last = fraction
        el = time.perf_counter() - self._t0
        end = "\n" if fraction >= 1.0 else ""
        sys.stderr.write(f"\r{self.label}: {100 * fraction:5.1f} %  ({el:5.1f} s){end}")
        sys.stderr.flush()

    def stage(self, label: str) -> "Progress":
        return Progress(label, self.enabled)

    def note(self, text: str) -> None:
        if self.enabled:
            sys.stderr.write(text + "\n")
