"""A sweep's spec: the sweepable parameters, parsing and checking a spec, its points.

A sweep is a grid (or a seeded random sample) over the parameters of the
identification run and the detection methods, times seeds, times methods.  A
parameter's key is a dotted path into the config that holds it
(``identify.push_amplitude`` is ``IdentifyConfig.push_amplitude``, ``sem.pi`` is
``SemOptions.pi``: ``SECTIONS``); its range, default and meaning are that field's
(scenarios.sweep.knobs), so nothing is restated here.  Each task
is one ``run_identify`` and one detection method (scenarios/sweep/detection.py) with its
seed; it is a pure function of its parameters, run with one BLAS thread, so the
same task gives the same numbers bit for bit in any process and on any engine.
The tasks and one task's run are ``scenarios.sweep.tasks``, the journal
``scenarios.sweep.journal``, the aggregates ``scenarios.sweep.aggregate``, the engines
``scenarios.sweep.engines``; presentation (files, figures, progress) is
``scenarios.cli.sweep``.

Tasks are keyed by a SHA-256 of their full parameters, seed, method and the code
version (the package version and a hash of the numerics' source files, no git), so
a rerun skips what a journal already holds.  A task that raises becomes an error
row; it does not stop the sweep.
"""
from __future__ import annotations

import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from . import knobs
from ..identify import IdentifyConfig
from .knobs import KnobError
from .options import MomentumOptions, SemOptions, TaskOptions

#: The detection methods (``scenarios.sweep.detection`` runs them; it takes this tuple, so that
#: a spec is refused before the detectors, scipy and the controllers, are imported).
METHODS = ("sem", "oracle", "residual-threshold", "single-gp", "student-t", "momentum-analytic", "momentum-gp")

__all__ = ["SpecError", "SECTIONS", "PARAMETERS", "flatten", "SweepSpec", "load_spec", "parse_spec", "count_tasks",
           "candidates", "METHODS", "ENGINES"]

ENGINES = ("local", "ray")

#: The configs a task is made of, by the first part of a sweep key (``identify.push_amplitude``).
SECTIONS = {"identify": IdentifyConfig, "sem": SemOptions, "momentum": MomentumOptions, "task": TaskOptions}
SpecError = KnobError  # a malformed spec: one line naming the key (exit status 2, nothing written)
#: dotted key -> (check, default as a spec writes it, meaning with unit): read from the configs'
#: sweepable fields (scenarios.sweep.knobs), nothing restated here.
PARAMETERS: dict[str, tuple[Callable, object, str]] = {
    f"{section}.{name}": (knob.check, knob.to_spec(default), knob.meaning)
    for section, cls in SECTIONS.items() for name, (knob, default) in knobs.knobs(cls).items()}
#: Keys of the specs before issue 20 whose field is named otherwise.
_RENAMED = {"sample_rate": "identify.rate_hz", "momentum_gain": "momentum.gain",
            "momentum_threshold": "momentum.threshold"}


def _unknown(where: str, key: str) -> SpecError:
    """The error for an unknown key; an undotted key of an older spec is told its new name."""
    new = _RENAMED.get(key) or next((k for k in PARAMETERS if k.split(".", 1)[1] == key), None)
    if new:
        return SpecError(f"{where}.{key}: keys are dotted paths into the configs now; use {new}")
    return SpecError(f"{where}.{key}: unknown parameter; known: {', '.join(PARAMETERS)}")


def flatten(table: dict, where: str) -> dict:
    """A [grid], [fixed] or [random] table with its config sections (``[grid.identify]`` or
    ``identify.x = ...``, nested tables in TOML) as dotted keys; dotted keys stay."""
    out = {}
    for k, v in table.items():
        items = [(f"{k}.{kk}", vv) for kk, vv in v.items()] if k in SECTIONS and isinstance(v, dict) else [(k, v)]
        for key, value in items:
            if key in out:
                raise SpecError(f"{where}.{key}: duplicated key")
            out[key] = value
    return out


_SPEC_KEYS = {"seeds", "methods", "grid", "fixed", "random", "description"}


@dataclass(frozen=True)
class SweepSpec:
    """grid: ((name, values), ...) in spec order; fixed: {name: value}; random: None or
    (samples, seed, ((name, (low, high) | [choices]), ...)); seeds, methods: tuples."""

    grid: tuple
    fixed: dict
    seeds: tuple[int, ...] | range
    methods: tuple[str, ...]
    random: tuple | None = None
    description: str = ""


def _duplicate_key(text: str) -> str | None:
    """The first key defined twice in one TOML table (tomllib's message does not name it)."""
    table, seen = "", set()
    for line in text.splitlines():
        head = re.match(r"\s*\[+\s*([^\]]+?)\s*\]+", line)
        if head:
            table = head.group(1)
            if ("[table]", table) in seen:
                return table
            seen.add(("[table]", table))
            continue
        m = re.match(r"\s*([A-Za-z0-9_.\"'-]+)\s*=", line)
        if m:
            k = (table, m.group(1).strip("\"'"))
            if k in seen:
                return f"{table}.{k[1]}" if table else k[1]
            seen.add(k)
    return None


def load_spec(path: Path) -> dict:
    """The raw spec dict of a TOML file; SpecError names a duplicated key or the syntax error."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise SpecError(f"cannot read sweep spec {str(path)!r}: {exc.strerror or exc}") from None
    dup = _duplicate_key(text)
    if dup:
        raise SpecError(f"{path}: duplicated key '{dup}'")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML: {exc}") from None


def _values(section: str, key: str, values) -> list:
    if key not in PARAMETERS:
        raise _unknown(section, key)
    if not isinstance(values, list):
        raise SpecError(f"{section}.{key}: expected a list of values, got {values!r}")
    if not values:
        raise SpecError(f"{section}.{key}: empty list, a sweep needs at least one value")
    check = PARAMETERS[key][0]
    out = [check(f"{section}.{key}", v) for v in values]
    if len({json.dumps(v) for v in out}) != len(out):
        raise SpecError(f"{section}.{key}: the same value twice in {values!r}")
    return out


def _seeds(v) -> tuple[int, ...]:
    if isinstance(v, dict):
        first, count = v.get("first"), v.get("count")
        if set(v) != {"first", "count"}:
            raise SpecError(f"seeds: expected {{first = N, count = M}}, got keys {sorted(v)}")
        first = knobs.number(0, 2**31, integer=True)("seeds.first", first)
        count = knobs.number(1, 10**6, integer=True)("seeds.count", count)
        return range(first, first + count)  # a range, not a tuple: counted without listing
    if not isinstance(v, list) or not v:
        raise SpecError("seeds: expected a non-empty list of seeds or {first = N, count = M}")
    out = tuple(knobs.number(0, 2**31, integer=True)("seeds", s) for s in v)
    if len(set(out)) != len(out):
        raise SpecError("seeds: a seed appears twice")
    return out


def _methods(v) -> tuple[str, ...]:
    if not isinstance(v, list) or not v:
        raise SpecError(f"methods: expected a non-empty list from {', '.join(METHODS)}")
    for m in v:
        if m not in METHODS:
            raise SpecError(f"methods: unknown method {m!r}; known: {', '.join(METHODS)}")
    if len(set(v)) != len(v):
        raise SpecError("methods: a method appears twice")
    return tuple(v)


def _random(raw) -> tuple:
    if not isinstance(raw, dict):
        raise SpecError("random: expected a table with samples, seed and parameter ranges")
    raw = flatten(raw, "random")
    samples = knobs.number(1, 10**6, integer=True)("random.samples", raw.get("samples"))
    seed = knobs.number(0, 2**31, integer=True)("random.seed", raw.get("seed", 0))
    ranges = []
    for key, v in raw.items():
        if key in ("samples", "seed"):
            continue
        if key not in PARAMETERS:
            raise _unknown("random", key)
        if isinstance(v, dict) and set(v) == {"choices"}:
            ranges.append((key, _values(f"random.{key}", key, v["choices"])))
        elif isinstance(v, list) and len(v) == 2 and key != "identify.push_amplitude":
            lo, hi = (PARAMETERS[key][0](f"random.{key}", x) for x in v)
            if not lo < hi:
                raise SpecError(f"random.{key}: empty range [{lo}, {hi}]")
            ranges.append((key, (lo, hi)))
        else:
            raise SpecError(f"random.{key}: expected [low, high] or {{choices = [...]}}, got {v!r}")
    if not ranges:
        raise SpecError("random: no parameter ranges given")
    return samples, seed, tuple(ranges)


def parse_spec(raw: dict) -> SweepSpec:
    """Validate a raw spec dict (from TOML and/or CLI flags). SpecError names the bad key."""
    for key in raw:
        if key not in _SPEC_KEYS:
            raise SpecError(f"{key}: unknown spec key; known: {', '.join(sorted(_SPEC_KEYS))} "
                            "(parameters go under [grid], [fixed] or [random])")
    grid_raw, fixed_raw = raw.get("grid", {}), raw.get("fixed", {})
    if not isinstance(grid_raw, dict) or not isinstance(fixed_raw, dict):
        raise SpecError("grid and fixed must be tables of parameter = value(s)")
    grid_raw, fixed_raw = flatten(grid_raw, "grid"), flatten(fixed_raw, "fixed")
    grid = tuple((k, _values("grid", k, v)) for k, v in grid_raw.items())
    fixed = {}
    for k, v in fixed_raw.items():
        if k in grid_raw:
            raise SpecError(f"fixed.{k}: duplicated key, also in [grid]")
        fixed[k] = _values("fixed", k, [v])[0]
    rnd = _random(raw["random"]) if "random" in raw else None
    if rnd is not None:
        for k, _ in rnd[2]:
            if k in grid_raw or k in fixed_raw:
                raise SpecError(f"random.{k}: duplicated key, also in [grid] or [fixed]")
    if "seeds" not in raw:
        raise SpecError("seeds: missing (a list of identification seeds or {first = N, count = M})")
    spec = SweepSpec(grid=grid, fixed=fixed, seeds=_seeds(raw["seeds"]),
                     methods=_methods(raw.get("methods", ["sem"])), random=rnd,
                     description=str(raw.get("description", "")))
    _check_combinations(spec)
    return spec


def _points(spec: SweepSpec) -> list[dict]:
    """Parameter points of the spec, defaults filled in, in spec order."""
    base = {k: v[1] for k, v in PARAMETERS.items()}
    base.update(spec.fixed)
    names = [k for k, _ in spec.grid]
    pts = [dict(base, **dict(zip(names, combo))) for combo in itertools.product(*(v for _, v in spec.grid))]
    if spec.random is None:
        return pts
    samples, seed, ranges = spec.random

    rng = np.random.default_rng(seed)
    out = []
    for p in pts:
        for _ in range(samples):
            q = dict(p)
            for k, r in ranges:
                if isinstance(r, list):
                    q[k] = r[int(rng.integers(len(r)))]
                elif isinstance(r[0], int) and isinstance(r[1], int):
                    q[k] = int(rng.integers(r[0], r[1] + 1))
                else:
                    q[k] = float(rng.uniform(r[0], r[1]))
            out.append(q)
    return out


def candidates(spec: SweepSpec, key: str) -> list:
    """Every value (or, for a random range, both ends) ``key`` takes in the spec."""
    for k, values in spec.grid:
        if k == key:
            return list(values)
    for k, r in (spec.random[2] if spec.random else ()):
        if k == key:
            return list(r)
    return [spec.fixed.get(key, PARAMETERS[key][1])]


def count_tasks(spec: SweepSpec) -> int:
    """The number of tasks, without listing them (points x seeds x methods)."""
    points = math.prod(len(v) for _, v in spec.grid) * (spec.random[0] if spec.random else 1)
    return points * len(spec.seeds) * len(spec.methods)


def _check_combinations(spec: SweepSpec) -> None:
    # every pair the spec can make (for a random range its ends: the worst case)
    for burn_in in candidates(spec, "sem.burn_in"):
        for n_iter in candidates(spec, "sem.n_iter"):
            if burn_in >= n_iter:
                raise SpecError(f"sem.burn_in: {burn_in} must be below sem.n_iter {n_iter}")
