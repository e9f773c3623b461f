"""``sea sweep``: robustness sweeps of identification + detection on a process pool or a Ray cluster.

A spec file (TOML) and/or flags name a grid or a seeded random sample over the
identification and classifier parameters, the seeds and the detection methods; every
task (one identify + one method with its seed) runs on ``--engine local`` (a process
pool, one BLAS thread per worker) or ``--engine ray``.  Writes into OUT:

* ``journal.jsonl``: one JSON line per finished task, appended as it finishes (the
  resume record: a rerun skips every task whose key it holds; error rows are retried);
  the first write that fails stops the sweep (scenarios/sweep/workdir.py has the out-dir rules);
* ``results.csv``: one row per task (parameters, seed, method, kept, caught, auc,
  caught_at_95_kept, unperturbed, perturbed, seconds, status, error), in task order;
* ``summary.json``: per cell (swept values x method) mean, 10th percentile and worst
  over the seeds, the worst seeds, and the spec;
* figures: ``heatmap.png`` (kept and caught over two swept parameters),
  ``caught_vs_push.png`` (caught vs push amplitude per method), ``roc.png``.

The command only (options, the one-line errors, progress, the files); numerics:
scenarios/sweep/spec.py (spec), tasks.py, journal.py, engines.py (engines), detection.py (methods);
the figures: scenarios/report/sweep.py.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
import sys
import time
from pathlib import Path

from .common import add_allow_large_argument, add_overwrite_argument, atomic_write, versions, write_json
from ..sweep.aggregate import aggregate
from ..sweep.engines import ray_module, run_local, run_ray
from ..sweep.journal import append_journal, read_journal
from ..sweep.spec import ENGINES, PARAMETERS, SpecError, candidates, count_tasks, flatten, load_spec, parse_spec
from ..sweep.tasks import ROW_FIELDS, Task, code_version, expand, spec_key
from ..sweep.workdir import JOURNAL, SweepDir

__all__ = ["add_arguments", "build_spec", "sweep", "main", "results_table", "EPILOG"]

EPILOG = """\
spec file (TOML):
  description = "what this sweep asks"
  methods = ["sem", "student-t", "momentum-gp"]   # default ["sem"]
  seeds = [500, 501]                 # or seeds = {first = 1000, count = 200}
  [grid]                             # the product of these lists
  identify.push_amplitude = [0.1, 0.3]   # one number = every push at that |amplitude|
  identify.torque_noise = [0.005, 0.012]
  [fixed]                            # one value each
  identify.push_amplitude = [0.06, 0.3]  # (in [fixed]: a [low, high] range)
  sem.pi = 0.9
  [random]                           # instead of or times the grid: seeded samples
  samples = 20
  seed = 0
  identify.friction_scale = [1.0, 3.0]   # uniform in [low, high]; integers stay integers
  sem.features = {choices = ["nominal", "augmented"]}

A key is a dotted path into a config: identify.* the identification run
(scenarios.identify.IdentifyConfig), sem.* the classifier, momentum.* the observers,
task.* the preset (scenarios/sweep/options.py); ranges and defaults are the fields'.

parameters:
""" + "\n".join(f"  {k:<30} {v[2]} (default {v[1]!r})" for k, v in PARAMETERS.items()) + """

methods: sem, residual-threshold, single-gp, student-t, momentum-analytic, momentum-gp

flags add to the spec: --grid KEY=V1,V2 --set KEY=V --seeds 500-519 --methods a,b.
A key given twice (in the spec or the flags), an unknown key, an empty list or an
out-of-range value (a negative noise) is one line naming the key, exit status 2,
and nothing written.  A sweep estimated past 10 min or 2 GB is refused unless
--allow-large.  OUT follows the rules of sea run (docs/cli.md section 2): the sweep
works in PARENT/.OUT.sweep-KEY and becomes OUT when every task is done; an
interrupted sweep keeps its journal there, and the same command resumes it (also
in a finished OUT of the same spec); a non-empty OUT of anything else is refused,
and --overwrite replaces only proven sea output.
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="?", type=Path, default=None, help="sweep spec file (TOML), see below")
    p.add_argument("--out", type=Path, default=Path("results/sweep"), help="output directory (default results/sweep)")
    p.add_argument("--engine", choices=ENGINES, default="local",
                   help="local: a process pool on this machine (default); ray: Ray's scheduler "
                        "(pip install .[cluster])")
    p.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--jobs", type=int, default=None,
                   help="workers (local) or CPUs of a local Ray (default: this machine's cores; 1 = serial)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2", help="a grid axis")
    p.add_argument("--set", action="append", default=[], metavar="KEY=V", help="a fixed parameter")
    p.add_argument("--seeds", default=None, help="seeds: 500-519 or 1,2,3")
    p.add_argument("--methods", default=None, help="comma-separated methods")
    p.add_argument("--heatmap", default=None, metavar="X,Y", help="the heatmap's two parameters")
    p.add_argument("--dry-run", action="store_true", help="print the task count and the estimate, and exit")
    add_overwrite_argument(p)
    add_allow_large_argument(p)


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _seeds_flag(text: str):
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-"))
            return {"first": a, "count": b - a + 1}
        return [int(x) for x in text.split(",")]
    except ValueError:
        raise SpecError(f"--seeds: expected FIRST-LAST or a comma list of integers, got {text!r}") from None


def _flag_pairs(flags: list[str], name: str) -> dict:
    out = {}
    for f in flags:
        key, sep, val = f.partition("=")
        if not sep:
            raise SpecError(f"--{name} {f!r}: expected KEY=VALUE")
        if key in out:
            raise SpecError(f"{'grid' if name == 'grid' else 'fixed'}.{key}: duplicated key in the flags")
        out[key] = [_value(v) for v in val.split(",")] if name == "grid" else _value(val)
    return out


def build_spec(args: argparse.Namespace):
    """The validated SweepSpec from the spec file and the flags (SpecError on bad input)."""
    raw = load_spec(args.spec) if args.spec is not None else {}
    for name, section in (("grid", "grid"), ("set", "fixed")):
        extra = _flag_pairs(getattr(args, name), name)
        table = raw[section] = flatten(raw.get(section, {}), section)
        for k, v in extra.items():
            if k in table:
                raise SpecError(f"{section}.{k}: duplicated key, in the spec file and the flags")
            table[k] = v
    if args.seeds is not None:
        raw["seeds"] = _seeds_flag(args.seeds)
    if args.methods is not None:
        raw["methods"] = [m for m in args.methods.split(",") if m]
    if args.jobs is not None and args.jobs < 1:
        raise SpecError(f"--jobs: must be at least 1, got {args.jobs}")
    return parse_spec(raw)


def _swept(spec) -> list[str]:
    names = [k for k, _ in spec.grid]
    return names + [k for k, _ in spec.random[2]] if spec.random else names


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, list):
        return repr(float(v[0])) if v[0] == v[1] else f"{float(v[0])!r}-{float(v[1])!r}"
    return repr(v) if isinstance(v, float) else str(v)


def results_table(tasks: list[Task], rows: dict) -> str:
    """The CSV text: one line per task with a row, in task order."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["index", "key", *PARAMETERS, "seed", "method", *ROW_FIELDS])
    for t in tasks:
        r = rows.get(t.key)
        if r is not None:
            w.writerow([t.index, t.key, *(_fmt(t.params[k]) for k in PARAMETERS), t.seed, t.method,
                        *(_fmt(r[k]) if k != "seconds" else f"{r[k]:.3f}" for k in ROW_FIELDS)])
    return buf.getvalue()


class _Progress:
    """done / total, rate and ETA on a terminal; silent when not a TTY or in CI."""

    def __init__(self, total: int, skipped: int):
        self.enabled = sys.stderr.isatty() and not os.environ.get("CI")
        self.total, self.done, self.errors, self.skipped = total, skipped, 0, skipped
        self.t0 = time.perf_counter()

    def __call__(self, row: dict) -> None:
        self.done += 1
        self.errors += row["status"] != "ok"
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        ran = self.done - self.skipped
        rate = ran / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        sys.stderr.write(f"\rsea sweep: {self.done}/{self.total} done ({self.skipped} skipped, {self.errors} "
                         f"errors), {rate:.2f} tasks/s, ETA {eta:6.0f} s ")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _estimate(spec, args):
    from .estimate import sweep_estimate

    duration = max(float(v) for v in candidates(spec, "identify.duration"))
    rate = max(float(v) for v in candidates(spec, "identify.rate_hz"))
    return sweep_estimate(count_tasks(spec), duration, rate, args.jobs or os.cpu_count() or 1)


def sweep(args: argparse.Namespace, where: dict | None = None) -> dict:
    """Validate everything, then run the tasks not in the journal and write the outputs.
    ``where["journal"]`` names the journal once the sweep has one (for the last line)."""
    from .estimate import check

    spec = build_spec(args)
    if args.engine == "ray":
        ray_module()
    if args.heatmap is not None and (len(args.heatmap.split(",")) != 2
                                     or any(k not in _swept(spec) for k in args.heatmap.split(","))):
        raise SpecError(f"--heatmap: expected two swept parameters X,Y of {_swept(spec)}, got {args.heatmap!r}")
    est = _estimate(spec, args)
    if args.dry_run:
        print(f"sea sweep: {count_tasks(spec)} tasks, estimated {est.describe()}")
        return {}
    check(est, args.allow_large)
    tasks = expand(spec)
    with SweepDir(args.out, spec_key(tasks), overwrite=args.overwrite) as out:
        journal = out / JOURNAL
        if where is not None:
            where["journal"] = journal
        done = {k: r for k, r in read_journal(journal).items() if r.get("status") == "ok"}
        todo = [t for t in tasks if t.key not in done]
        progress = _Progress(len(tasks), len(tasks) - len(todo))
        rows = {t.key: done[t.key] for t in tasks if t.key in done}

        def on_row(task: Task, row: dict) -> None:
            append_journal(journal, row)  # a write error stops the sweep here, at its first task
            rows[task.key] = row
            progress(row)

        jobs = args.jobs or os.cpu_count() or 1
        try:
            if args.engine == "ray":
                run_ray(todo, jobs, args.address, on_row)
            else:
                run_local(todo, jobs, on_row)
        except KeyboardInterrupt:  # the tables of what finished, for a look before the resume
            with contextlib.suppress(OSError):
                _write_outputs(out, spec, tasks, rows, args)
            raise
        _write_outputs(out, spec, tasks, rows, args)
    return dict(tasks=len(tasks), ran=len(todo), skipped=len(tasks) - len(todo),
                errors=sum(r["status"] != "ok" for r in rows.values()))


def _write_outputs(out: Path, spec, tasks, rows, args) -> None:
    text = results_table(tasks, rows)
    atomic_write(out / "results.csv", lambda tmp: Path(tmp).write_text(text))
    swept = _swept(spec)
    cells = aggregate(tasks, rows, swept)
    write_json(out / "summary.json", dict(
        description=spec.description, tasks=len(tasks), finished=len(rows),
        errors=sum(r["status"] != "ok" for r in rows.values()), swept=swept, seeds=list(spec.seeds),
        methods=list(spec.methods), fixed=spec.fixed, code_version=code_version(), cells=cells,
        metrics="kept: unperturbed samples labelled nominal / all unperturbed; caught: perturbed labelled "
                "perturbed / all perturbed (ambiguous left out); auc: Mann-Whitney U / (n_pos n_neg) of the "
                "per-sample score; caught_at_95_kept: caught at the score threshold that keeps 95 %; p10 the "
                "10th percentile over the seeds (linear interpolation), worst the minimum",
        versions=versions()))
    from ..report.sweep import figures  # matplotlib: only once a sweep has rows
    figures(out, tasks, rows, swept, args.heatmap.split(",") if args.heatmap else None)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sea sweep", description=(__doc__ or "").strip().splitlines()[0].replace("``", ""),
                                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return run(p.parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Run a parsed ``sea sweep``: one-line errors (exit 2 bad input, 1 a failure or a write
    error), SIGINT 130 and SIGTERM 143 with the journal kept for the resume."""
    from .adapter import as_command

    where: dict = {}
    summary: dict = {}

    def left() -> str:
        j = where.get("journal")
        n = len(read_journal(j)) if j is not None and j.is_file() else 0
        if not n:
            return "nothing written"
        return f"{n} finished task{'s' * (n != 1)} kept in {j}: rerun the same command to resume"

    status = as_command("sea sweep", lambda: summary.update(sweep(args, where)), left=left)
    if status == 0 and summary:
        print(f"sea sweep: {summary['tasks']} tasks, {summary['ran']} run, {summary['skipped']} skipped, "
              f"{summary['errors']} errors -> {args.out}")
    return status


if __name__ == "__main__":
    sys.exit(main())
