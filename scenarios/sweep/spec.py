"""A sweep's spec: the sweepable parameters, parsing and checking a spec, its points.

A sweep is a grid (or a seeded random sample) over named parameters of the
identification run and the detection methods, times seeds, times methods.  Each task
is one ``run_identify`` and one detection method (scenarios/sweep/detection.py) with its
seed; it is a pure function of its parameters, run with one BLAS thread, so the
same task gives the same numbers bit for bit in any process and on any engine.
The tasks and one task's run are ``scenarios.sweep.tasks``, the journal
``scenarios.sweep.journal``, the aggregates ``scenarios.sweep.aggregate``, the engines
``scenarios.sweep.engines``; presentation (files, figures, progress) is
``scenarios.sweep.command``.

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

from ..common import UsageError

#: The detection methods (``scenarios.sweep.detection`` runs them; it takes this tuple, so that
#: a spec is refused before the detectors, scipy and the controllers, are imported).
METHODS = ("sem", "oracle", "residual-threshold", "single-gp", "student-t", "momentum-analytic", "momentum-gp")
from ..families import FAMILIES  # noqa: E402  (numpy-free)

__all__ = ["SpecError", "PARAMETERS", "SweepSpec", "load_spec", "parse_spec", "count_tasks", "candidates",
           "METHODS", "ENGINES"]

ENGINES = ("local", "ray")


class SpecError(UsageError):
    """A malformed sweep spec: one line naming the key (exit status 2, nothing written)."""


def _num(lo=None, hi=None, *, lo_open=False, hi_open=False, integer=False):
    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
            raise SpecError(f"{key}: expected {'an integer' if integer else 'a number'}, got {v!r}")
        if not math.isfinite(v) or (lo is not None and (v <= lo if lo_open else v < lo)) \
                or (hi is not None and (v >= hi if hi_open else v > hi)):
            lb = "(" if lo_open else "["
            rb = ")" if hi_open else "]"
            raise SpecError(f"{key}: {v!r} is outside {lb}{lo if lo is not None else '-inf'}, "
                            f"{hi if hi is not None else 'inf'}{rb}")
        return int(v) if integer else float(v)
    return check


def _push(key, v):
    pair = v if isinstance(v, list) else [v, v]
    if len(pair) != 2:
        raise SpecError(f"{key}: expected a number or [low, high] in N m, got {v!r}")
    lo, hi = (_num(0.0, 5.0, lo_open=True)(key, x) for x in pair)
    if lo > hi:
        raise SpecError(f"{key}: low {lo} is above high {hi}")
    return [lo, hi]


def _rate(key, v):
    v = _num(0.0, 1000.0, lo_open=True)(key, v)
    if abs(1000.0 / v - round(1000.0 / v)) > 1e-9:
        raise SpecError(f"{key}: {v} Hz does not divide the 1000 Hz control rate (use 10, 20, 25, 40, 50, ...)")
    return v


def _choice(*options):
    def check(key, v):
        if v not in options:
            raise SpecError(f"{key}: expected one of {', '.join(options)}, got {v!r}")
        return v
    return check


def _path(key, v):
    if not isinstance(v, str):
        raise SpecError(f"{key}: expected a file path ('' = the default model), got {v!r}")
    if v and not Path(v).is_file():
        raise SpecError(f"{key}: no such file {v!r}")
    return v


_ZERO_OK = ("load_friction_scale", "stribeck_scale", "viscous_scale", "torque_kd_scale")
_FAMILY = ("plant", "inertia_scale", "mgr_scale", "coulomb_scale", "load_friction_scale", "stribeck_scale",
           "stribeck_speed_scale", "viscous_scale", "torque_bias", "torque_kp_scale", "torque_kd_scale",
           "velocity_filter_scale", "push_shape", "push_duty")
#: name -> (checker, default, meaning with unit).  The sweepable parameters.
PARAMETERS: dict[str, tuple[Callable, object, str]] = {
    "push_amplitude": (_push, [0.1, 0.8], "hand push |amplitude|, N m: a number (every push) or [low, high]"),
    "release_share": (_num(0.0, 1.0), 0.0, "share of pushes that are slow ramps released at once, 0-1"),
    "torque_noise": (_num(0.0, 1.0), 0.005, "spring-torque sensor noise std, N m"),
    "encoder_bits": (_num(8, 32, integer=True), 18, "encoder resolution, bits per revolution"),
    "sample_rate": (_rate, 20.0, "dataset sample rate, Hz (divides 1000)"),
    "friction_scale": (_num(0.0, 20.0, lo_open=True), 1.0, "factor on the load's dry and viscous friction"),
    "duration": (_num(8.25, 100.0), 16.5, "identification run, s"),
    "passes": (_num(1, 20, integer=True), 2, "full sweeps of the range of motion"),
    "model": (_path, "", "MJCF scene file ('' = the default model)"),
    "features": (_choice("nominal", "augmented"), "augmented", "classifier state (augmented adds sgn(theta_dot))"),
    "window_s": (_num(0.0, 2.0, lo_open=True), 0.25, "leave-window-out half width, s"),
    "pi": (_num(0.5, 1.0, lo_open=True, hi_open=True), 0.95, "label prior stay probability per 20 Hz sample"),
    "n_iter": (_num(2, 500, integer=True), 24, "SEM iterations per chain"),
    "burn_in": (_num(1, 499, integer=True), 12, "SEM iterations discarded"),
    "threshold_c": (_num(0.0, 20.0, lo_open=True), 2.5, "robust sigmas of the SEM's threshold initialisation"),
    "sigma_n_floor": (_num(0.0, 1.0, lo_open=True), 0.02, "lower bound of the nominal GP's sigma_n, x std(tau)"),
    "sampler_seed": (_num(0, 2**31, integer=True), 0, "seed of the SEM's sampler"),
    "mean": (_choice("none", "rigid-body"), "none",
             "the SEM's nominal mean: none (zero-mean GP) or rigid-body (explicit basis, docs/sweeps.md)"),
    "label_threshold": (_num(0.0, 1.0, lo_open=True, hi_open=True), 0.5,
                        "P(perturbed) above which the SEM labels a sample perturbed"),
    "select": (_choice("none", "standstill", "auto"), "none",
               "the SEM's options chosen from the data (learning.selection): none, standstill, auto"),
    "standstill_speed": (_num(0.0, 10.0, lo_open=True), 0.017,
                         "rad/s below which a sample is standstill (no say in its label)"),
    # the plant family (issue 18; scenarios.identify.IdentifyConfig): factors on the plant's own values
    "plant": (_choice("rig", "ode"), "rig", "rig (MuJoCo) or ode (the independent ODE plant, testbed/ode_plant.py)"),
    "family": (_choice("", *FAMILIES), "", "a plant family of scenarios/families.py ('' = none): its knobs and the "
               "hard regime replace those of the task"),
    **{k: (_num(0.0, 20.0, lo_open=k not in _ZERO_OK), 1.0, f"factor on the plant's {m}") for k, m in (
        ("inertia_scale", "load inertia (plant ode)"), ("mgr_scale", "m g r (plant ode)"),
        ("coulomb_scale", "Coulomb base"), ("load_friction_scale", "friction growth with the gravity load"),
        ("stribeck_scale", "Stribeck excess"), ("stribeck_speed_scale", "Stribeck speed"),
        ("viscous_scale", "viscous friction"), ("torque_kp_scale", "torque-loop Kp"),
        ("torque_kd_scale", "torque-loop Kd"), ("velocity_filter_scale", "velocity filters' time constants"))},
    "torque_bias": (_num(-1.0, 1.0), 0.0, "constant offset of the spring-torque reading, N m"),
    "push_shape": (_choice("smooth", "ramp-release", "trapezoid", "step"), "smooth",
                   "shape of the pushes that are not ramp-release"),
    "push_duty": (_num(0.05, 0.8), 0.30, "share of the time pushed"),
    "momentum_gain": (_num(0.0, 999.0, lo_open=True), 50.0, "momentum observer bandwidth K_O, 1/s"),
    "momentum_threshold": (_num(0.0, 10.0, lo_open=True), 0.0,
                           "momentum observer threshold, N m (0 = median + 2.5 robust sigmas)"),
}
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
        raise SpecError(f"{section}.{key}: unknown parameter; known: {', '.join(PARAMETERS)}")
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
        first = _num(0, 2**31, integer=True)("seeds.first", first)
        count = _num(1, 10**6, integer=True)("seeds.count", count)
        return range(first, first + count)  # a range, not a tuple: counted without listing
    if not isinstance(v, list) or not v:
        raise SpecError("seeds: expected a non-empty list of seeds or {first = N, count = M}")
    out = tuple(_num(0, 2**31, integer=True)("seeds", s) for s in v)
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
    samples = _num(1, 10**6, integer=True)("random.samples", raw.get("samples"))
    seed = _num(0, 2**31, integer=True)("random.seed", raw.get("seed", 0))
    ranges = []
    for key, v in raw.items():
        if key in ("samples", "seed"):
            continue
        if key not in PARAMETERS:
            raise SpecError(f"random.{key}: unknown parameter; known: {', '.join(PARAMETERS)}")
        if isinstance(v, dict) and set(v) == {"choices"}:
            ranges.append((key, _values(f"random.{key}", key, v["choices"])))
        elif isinstance(v, list) and len(v) == 2 and key != "push_amplitude":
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
    import numpy as np  # here: a spec is refused before numpy is imported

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
    for burn_in in candidates(spec, "burn_in"):
        for n_iter in candidates(spec, "n_iter"):
            if burn_in >= n_iter:
                raise SpecError(f"burn_in: {burn_in} must be below n_iter {n_iter}")
