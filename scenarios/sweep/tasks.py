"""A sweep's tasks: one identify run and one detection method per seed, keyed for resume.

Each task is a pure function of its parameters, run with one BLAS thread, so the same
task gives the same numbers bit for bit in any process and on any engine.  Tasks are
keyed by a SHA-256 of their full parameters, seed, method and the code version (the
package version and a hash of the numerics' source files, no git), so a rerun skips
what a journal already holds.  A task that raises becomes an error row; it does not
stop the sweep.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from threadpoolctl import threadpool_limits

import learning  # lazy packages: the GPs and MuJoCo load when a task runs
import testbed

from ..protocols.families import family_knobs
from ..identify import IdentifyConfig, run_identify
from .detection import detect
from .spec import PARAMETERS, SweepSpec, _points

__all__ = ["Task", "expand", "spec_key", "code_version", "run_task", "task_row", "ROW_FIELDS"]


@dataclass(frozen=True)
class Task:
    """One identify + one detection method: index in the sweep, params (all of
    PARAMETERS), seed, method, and key (the SHA-256 resume key)."""

    index: int
    params: dict
    seed: int
    method: str
    key: str

    def as_dict(self) -> dict:
        return dict(index=self.index, params=self.params, seed=self.seed, method=self.method, key=self.key)


def expand(spec: SweepSpec, version: str | None = None) -> list[Task]:
    """Every task of the spec: points x seeds x methods, in that order."""
    version = version or code_version()
    tasks = []
    for p in _points(spec):
        for seed in spec.seeds:
            for m in spec.methods:
                blob = json.dumps(dict(params=p, seed=seed, method=m, code=version), sort_keys=True)
                tasks.append(Task(len(tasks), p, seed, m, hashlib.sha256(blob.encode()).hexdigest()[:20]))
    return tasks


def spec_key(tasks: list[Task]) -> str:
    """What a sweep asks, apart from the code that answers: the hash of its tasks' keys
    without the code version (a resume across a code change is still the same sweep)."""
    h = hashlib.sha256()
    for t in tasks:
        h.update(json.dumps(dict(params=t.params, seed=t.seed, method=t.method), sort_keys=True).encode())
    return h.hexdigest()[:32]


_SOURCES = ("testbed", "learning", "controllers", "models")
#: the scenarios' files a task runs: its experiments, every protocol (the families, the ODE
#: plant's adapter, the rates), the sweep's own modules and the shared argument checks
_SCENARIO_SOURCES = ("identify.py", "classify.py", "modes.py", "protocols", "sweep", "cli/common.py")


def source_files() -> list[Path]:
    """The files whose bytes make a task's answer: the numerics' packages, the models, and
    the scenarios' files a task runs (tests/scenarios/test_sweep.py checks that every module
    of ours a task imports is among them)."""
    root = Path(__file__).resolve().parents[2]
    files = [f for d in _SOURCES for f in sorted((root / d).rglob("*")) if f.suffix in (".py", ".xml")]
    models = Path(testbed.__file__).parent / "models"
    files += sorted(models.glob("*.xml")) if models.is_dir() else []
    for n in _SCENARIO_SOURCES:
        path = root / "scenarios" / n
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return files


def code_version() -> str:
    """Package version + SHA-256 of the numerics' source files (git-free)."""
    root = Path(__file__).resolve().parents[2]
    h = hashlib.sha256()
    for f in source_files():
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    try:
        v = metadata.version("sea-testbed")
    except metadata.PackageNotFoundError:
        v = "0"
    return f"{v}+{h.hexdigest()[:16]}"


ROW_FIELDS = ("kept", "caught", "auc", "caught_at_95_kept", "unperturbed", "perturbed", "seconds", "status", "error")


def _section(params: dict, section: str) -> dict:
    """The ``section.*`` values of a task's params, by field name."""
    return {k.split(".", 1)[1]: v for k, v in params.items() if k.split(".", 1)[0] == section}


def _identify_config(params: dict, seed: int):
    """The task's IdentifyConfig: its ``identify.*`` values, a family's knobs over them."""
    values = _section(params, "identify")
    if params.get("task.family"):
        values.update(family_knobs(params["task.family"]))
    values["model"] = Path(values["model"]) if values.get("model") else None
    values["push_amplitude"] = tuple(values["push_amplitude"])
    return IdentifyConfig(seed=seed, **values)


def _options(params: dict) -> dict:
    """The detection options of ``detection.detect``: the ``sem.*`` values (the SEM's own
    defaults left out, so that a spec without them runs DisturbanceSEM's) and the observers'."""
    sem = _section(params, "sem")
    opts = {k: sem[k] for k in ("features", "window_s", "pi", "n_iter", "burn_in", "threshold_c",
                                "sigma_n_floor", "sampler_seed")}
    for key in ("label_threshold", "standstill_speed", "mean", "select"):
        if sem[key] != PARAMETERS[f"sem.{key}"][1]:
            opts[key] = sem[key]
    momentum = _section(params, "momentum")
    if momentum["gain"] is not None:
        opts["momentum_gain"] = momentum["gain"]
    if momentum["threshold"] > 0:
        opts["momentum_threshold"] = momentum["threshold"]
    return opts


def run_task(task: dict) -> dict:
    """One task (``Task.as_dict()``) -> its result row (ROW_FIELDS plus key and ``roc``,
    the true-positive rate on learning.roc.FPR_GRID).  Never raises for a failing
    task: the row says status "error" and the exception in one line."""
    return task_row(task["key"], task["method"], task["params"], seed=task["seed"])


def task_row(key: str, method: str, params: dict, ident=None, *, seed: int | None = None) -> dict:
    """The result row of one detection ``method`` on the identification run ``ident``
    (run here from ``params`` and ``seed`` when None), with one BLAS thread; a failure is
    a row with status "error"."""
    t0 = time.perf_counter()
    row = dict(key=key, kept=None, caught=None, auc=None, caught_at_95_kept=None, unperturbed=None,
               perturbed=None, roc=None, status="ok", error="")
    try:
        with threadpool_limits(1):
            if ident is None:
                ident = run_identify(_identify_config(params, seed))
            det = detect(ident, method, _options(params))
            label = ident.dataset.label
            c = learning.confusion(det.labels, label)
            row.update(kept=c.unperturbed_kept_rate, caught=c.perturbed_caught_rate, auc=learning.auc(det.score, label),
                       caught_at_95_kept=learning.caught_at_kept(det.score, label, 0.95),
                       unperturbed=c.unperturbed_total, perturbed=c.perturbed_total)
            if c.unperturbed_total and c.perturbed_total:
                row["roc"] = [float(x) for x in learning.roc_on_grid(det.score, label)]
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - a failing task is a row, the sweep goes on
        row.update(status="error", error=f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500])
    for k in ("kept", "caught", "auc", "caught_at_95_kept"):
        if row[k] is not None and not math.isfinite(row[k]):
            row[k] = None
    row["seconds"] = time.perf_counter() - t0
    return row
