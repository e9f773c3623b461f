"""A config field a sweep may turn: its default, its range check and its meaning with unit.

``sweepable(default, check, meaning)`` is a ``dataclasses.field`` that carries the
check and the meaning in its metadata; ``knobs(cls)`` lists a config's sweepable
fields.  The config validates its own fields with the same checks (``check_knobs``),
and the sweep's keys are dotted paths into the configs (``identify.push_amplitude``,
``sem.pi``: scenarios/sweep/spec.py reads them from here), so a range or a default is
stated once, on the config's field.

A check is ``check(key, value) -> value`` (the value as the config holds it) and
raises ``KnobError`` naming ``key`` in one line.  Numpy-free: a spec or a command
line is refused before the numerics are imported.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

from ..cli.common import UsageError

__all__ = ["KnobError", "Knob", "sweepable", "knobs", "check_knobs", "number", "choice", "amplitude_range",
           "divides_rate", "model_file"]


class KnobError(UsageError):
    """A value outside a knob's range: one line naming the key (exit status 2)."""


def _as_is(value):
    return value


@dataclasses.dataclass(frozen=True)
class Knob:
    """check(key, value) -> value; meaning: what it is, with unit; to_spec: the config's
    value as a spec writes it (a tuple as a list, a path as a string)."""

    check: Callable
    meaning: str
    to_spec: Callable = _as_is


def sweepable(default, check: Callable, meaning: str, *, to_spec: Callable = _as_is):
    """A dataclass field with ``default`` that a sweep may turn (``Knob`` in its metadata)."""
    return dataclasses.field(default=default, metadata={"knob": Knob(check, meaning, to_spec)})


def knobs(cls) -> dict[str, tuple[Knob, object]]:
    """field name -> (Knob, default) of the sweepable fields of dataclass ``cls``, in field order."""
    return {f.name: (f.metadata["knob"], f.default) for f in dataclasses.fields(cls) if "knob" in f.metadata}


def check_knobs(config) -> None:
    """Check every sweepable field of ``config`` with its knob's check (KnobError names the field)."""
    for name, (knob, _) in knobs(type(config)).items():
        knob.check(name, knob.to_spec(getattr(config, name)))


def number(lo=None, hi=None, *, lo_open=False, hi_open=False, integer=False) -> Callable:
    """A finite number in [lo, hi] (an open end with ``lo_open`` / ``hi_open``); an int with ``integer``."""
    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
            raise KnobError(f"{key}: expected {'an integer' if integer else 'a number'}, got {v!r}")
        if not math.isfinite(v) or (lo is not None and (v <= lo if lo_open else v < lo)) \
                or (hi is not None and (v >= hi if hi_open else v > hi)):
            lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
            raise KnobError(f"{key}: {v!r} is outside {lb}{lo if lo is not None else '-inf'}, "
                            f"{hi if hi is not None else 'inf'}{rb}")
        return int(v) if integer else float(v)
    return check


def choice(*options) -> Callable:
    """One of ``options``."""
    def check(key, v):
        if v not in options:
            raise KnobError(f"{key}: expected one of {', '.join(map(str, options))}, got {v!r}")
        return v
    return check


def amplitude_range(key, v):
    """A number (low = high) or [low, high] in (0, 5] N m, low <= high; as a list."""
    pair = list(v) if isinstance(v, (list, tuple)) else [v, v]
    if len(pair) != 2:
        raise KnobError(f"{key}: expected a number or [low, high] in N m, got {v!r}")
    lo, hi = (number(0.0, 5.0, lo_open=True)(key, x) for x in pair)
    if lo > hi:
        raise KnobError(f"{key}: low {lo} is above high {hi}")
    return [lo, hi]


def divides_rate(key, v):
    """A sample rate in Hz that divides the 1000 Hz control rate."""
    v = number(0.0, 1000.0, lo_open=True)(key, v)
    if abs(1000.0 / v - round(1000.0 / v)) > 1e-9:
        raise KnobError(f"{key}: {v} Hz does not divide the 1000 Hz control rate (use 10, 20, 25, 40, 50, ...)")
    return v


def model_file(key, v):
    """An MJCF file path, '' for the default model (a spec's spelling of None)."""
    if not isinstance(v, str):
        raise KnobError(f"{key}: expected a file path ('' = the default model), got {v!r}")
    if v and not Path(v).is_file():
        raise KnobError(f"{key}: model file not found: {v!r}")
    return v


def path_to_spec(v) -> str:
    """A config's model path as a spec writes it: '' for None."""
    return "" if v is None else str(v)
