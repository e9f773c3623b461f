"""sea sweep: a 4-task sweep on the local pool and on Ray gives the same table; resume
reruns nothing finished; a raising task is an error row; a malformed spec is one line,
exit 2, nothing written."""
from __future__ import annotations

import csv
import io
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli.sweep import main

#: 4 tasks: 2 seeds x 2 methods, short runs (10 s, 200 samples at 20 Hz), the cheap methods.
SPEC = """\
description = "test sweep"
methods = ["residual-threshold", "student-t"]
seeds = [500, 501]
[fixed]
identify.duration = 10.0
identify.push_amplitude = [0.2, 0.6]
"""


def _write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _table(out: Path) -> list[dict]:
    """results.csv without the timing column."""
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    for r in rows:
        r.pop("seconds")
    return rows


def _sweep(capsys, *argv) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The 4-task sweep on a local pool of 2 workers: (out dir, table)."""
    tmp = tmp_path_factory.mktemp("sweep-local")
    spec = _write(tmp, SPEC)
    assert main([str(spec), "--out", str(tmp / "out"), "--jobs", "2"]) == 0
    return tmp / "out", _table(tmp / "out")


def test_local_sweep_writes_one_row_per_task(local_run):
    out, table = local_run
    assert [r["index"] for r in table] == ["0", "1", "2", "3"]
    assert [(r["seed"], r["method"]) for r in table] == [("500", "residual-threshold"), ("500", "student-t"),
                                                         ("501", "residual-threshold"), ("501", "student-t")]
    assert all(r["status"] == "ok" and r["error"] == "" for r in table)
    for r in table:
        assert 0.5 < float(r["kept"]) <= 1 and 0 <= float(r["caught"]) <= 1 and 0.5 < float(r["auc"]) <= 1
        assert r["identify.push_amplitude"] == "0.2-0.6" and r["identify.duration"] == "10.0"
    s = json.loads((out / "summary.json").read_text())
    assert s["tasks"] == 4 and s["finished"] == 4 and s["errors"] == 0 and len(s["cells"]) == 2
    cell = next(c for c in s["cells"] if c["method"] == "student-t")
    caught = [float(r["caught"]) for r in table if r["method"] == "student-t"]
    assert cell["caught"]["mean"] == pytest.approx(sum(caught) / 2) and cell["caught"]["worst"] == min(caught)
    assert (out / "roc.png").is_file() and len((out / "journal.jsonl").read_text().splitlines()) == 4


def test_serial_run_gives_the_same_table(local_run, tmp_path, capsys):
    spec = _write(tmp_path, SPEC)
    rc, _, _ = _sweep(capsys, spec, "--out", tmp_path / "out", "--jobs", "1")
    assert rc == 0 and _table(tmp_path / "out") == local_run[1]


def test_ray_engine_gives_the_same_table(local_run, tmp_path, capsys):
    pytest.importorskip("ray")
    spec = _write(tmp_path, SPEC)
    rc, out, err = _sweep(capsys, spec, "--out", tmp_path / "out", "--engine", "ray", "--jobs", "2")
    assert rc == 0, err
    assert _table(tmp_path / "out") == local_run[1]


def test_resume_reruns_nothing_finished(local_run, tmp_path, capsys):
    half = _write(tmp_path, SPEC.replace("seeds = [500, 501]", "seeds = [500]"), "half.toml")
    rc, out, _ = _sweep(capsys, half, "--out", tmp_path / "out", "--jobs", "1")
    assert rc == 0 and "2 tasks, 2 run, 0 skipped" in out
    with open(tmp_path / "out" / "journal.jsonl", "a") as f:
        f.write('{"key": "torn, an interrupted wri')  # a torn last line is ignored
    rc, _, err = _sweep(capsys, _write(tmp_path, SPEC), "--out", tmp_path / "out", "--jobs", "2")
    assert rc == 2 and "not empty" in err  # another spec: refused without --overwrite
    rc, out, _ = _sweep(capsys, tmp_path / "spec.toml", "--out", tmp_path / "out", "--jobs", "2", "--overwrite")
    assert rc == 0 and "4 tasks, 2 run, 2 skipped, 0 errors" in out  # the old journal's tasks are reused
    assert _table(tmp_path / "out") == local_run[1]
    rc, out, _ = _sweep(capsys, tmp_path / "spec.toml", "--out", tmp_path / "out")
    assert rc == 0 and "4 tasks, 0 run, 4 skipped" in out


def test_interrupted_sweep_keeps_finished_tasks(local_run, tmp_path):
    """SIGTERM in the middle: the finished tasks stay in the journal, the rerun does the rest."""
    spec = _write(tmp_path, SPEC)
    cmd = [sys.executable, "-m", "scenarios.cli", "sweep", str(spec), "--out", str(tmp_path / "out"), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def journal():
        return next(iter(tmp_path.glob(".out.sweep-*/journal.jsonl")), None)  # the sweep's working folder

    t0 = time.monotonic()
    while not (journal() and journal().read_text().count("\n") >= 1) and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    finished = journal().read_text().count("\n")
    assert proc.returncode == 143 and err.strip() == (f"sea sweep: interrupted, {finished} finished task"
                                                      f"{'s' * (finished > 1)} kept in {journal()}: rerun the "
                                                      "same command to resume")
    assert 1 <= finished < 4 and not (tmp_path / "out").exists()  # the out dir appears whole or not at all
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and f"{4 - finished} run, {finished} skipped" in r.stdout
    assert _table(tmp_path / "out") == local_run[1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "spec.toml"]  # the working folder became out


def test_a_raising_task_is_an_error_row(tmp_path, capsys):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body></worldbody></mujoco>")
    spec = _write(tmp_path, SPEC.replace('seeds = [500, 501]', 'seeds = [500]')
                  + f'[grid]\nidentify.model = ["", "{bad}"]\n')
    rc, out, _ = _sweep(capsys, spec, "--out", tmp_path / "out", "--jobs", "2")
    assert rc == 0 and "4 tasks, 4 run, 0 skipped, 2 errors" in out
    table = _table(tmp_path / "out")
    assert [r["status"] for r in table] == ["ok", "ok", "error", "error"]
    assert all("Error" in r["error"] and r["kept"] == "" for r in table[2:])
    # error rows are retried on a rerun, finished ones are not
    rc, out, _ = _sweep(capsys, spec, "--out", tmp_path / "out", "--jobs", "2")
    assert "2 run, 2 skipped, 2 errors" in out


@pytest.mark.parametrize("text, key", [
    (SPEC + "[grid]\nidentify.pushh_amplitude = [0.1]\n", "grid.identify.pushh_amplitude"),
    (SPEC + "[grid]\nidentify.torque_noise = []\n", "grid.identify.torque_noise"),
    (SPEC.replace("identify.duration = 10.0", "identify.duration = 10.0\nidentify.torque_noise = -0.01"),
     "fixed.identify.torque_noise"),
    (SPEC + "[grid]\nidentify.torque_noise = [0.01]\nidentify.torque_noise = [0.02]\n", "grid.identify.torque_noise"),
    (SPEC + "[grid]\nidentify.duration = [10.0, 12.0]\n", "fixed.identify.duration"),
    (SPEC.replace('"student-t"', '"magic"'), "methods"),
    (SPEC.replace("seeds = [500, 501]", "seeds = []"), "seeds"),
    (SPEC.replace("identify.duration = 10.0", 'identify.duration = 10.0\nsem.mean = "magic"'), "fixed.sem.mean"),
    (SPEC.replace("identify.duration = 10.0", "identify.duration = 10.0\nsem.label_threshold = 1.5"),
     "fixed.sem.label_threshold"),
    # a spec of before issue 20 (undotted keys) is told the new name
    (SPEC + "[grid]\ntorque_noise = [0.01]\n", "use identify.torque_noise"),
    (SPEC + "[grid]\nsample_rate = [10.0]\n", "use identify.rate_hz"),
    # a key of one section under another
    (SPEC + "[grid]\nsem.torque_noise = [0.01]\n", "grid.sem.torque_noise"),
])
def test_malformed_spec_is_one_line_exit_2_nothing_written(tmp_path, capsys, text, key):
    spec = _write(tmp_path, text)
    rc, out, err = _sweep(capsys, spec, "--out", tmp_path / "out")
    assert rc == 2 and err.count("\n") == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_flags_duplicating_the_spec_are_refused(tmp_path, capsys):
    spec = _write(tmp_path, SPEC)
    rc, _, err = _sweep(capsys, spec, "--grid", "identify.duration=8.5,9", "--out", tmp_path / "out")
    assert rc == 2 and "duration" in err and not (tmp_path / "out").exists()


def test_ray_missing_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    rc, _, err = _sweep(capsys, _write(tmp_path, SPEC), "--engine", "ray", "--out", tmp_path / "out")
    assert rc == 2 and "pip install .[cluster]" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_help_documents_the_spec_and_every_parameter(capsys):
    from scenarios.sweep.spec import PARAMETERS

    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    for word in (*PARAMETERS, "--engine", "--address", "[grid]", "[random]", "seeds = {first"):
        assert word in text


def test_random_sample_is_seeded(tmp_path):
    from scenarios.sweep.tasks import expand
    from scenarios.sweep.spec import parse_spec
    raw = dict(seeds=[1], methods=["sem"], random={"samples": 5, "seed": 3, "identify.friction_scale": [1.0, 3.0],
                                                    "identify.encoder_bits": [12, 18]})
    a, b = expand(parse_spec(raw), "v"), expand(parse_spec(raw), "v")
    assert [t.params for t in a] == [t.params for t in b] and len(a) == 5
    assert all(1.0 <= t.params["identify.friction_scale"] <= 3.0 and isinstance(t.params["identify.encoder_bits"], int)
               for t in a)
    assert len({t.key for t in a}) == 5
    raw["random"]["seed"] = 4
    assert [t.params for t in expand(parse_spec(raw), "v")] != [t.params for t in a]


def test_a_spec_without_keys_runs_the_estimators_defaults():
    """The sweep's defaults are the configs' (no second schema): the SEM a default task builds
    is DisturbanceSEM() field for field, and its IdentifyConfig is IdentifyConfig()."""
    import dataclasses

    from learning import DisturbanceSEM
    from learning.separation import EXPLICIT_MEAN_OPTIONS
    from learning.rates import prior_per_sample, window_samples
    from scenarios.identify import IdentifyConfig
    from scenarios.sweep.spec import PARAMETERS
    from scenarios.sweep.tasks import _identify_config, _options

    defaults = {k: v[1] for k, v in PARAMETERS.items()}
    opts = _options(defaults)
    assert not {"mean", "label_threshold", "standstill_speed", "select", "momentum_gain"} & set(opts)
    sem = DisturbanceSEM(pi=prior_per_sample(opts.pop("pi"), 0.05), window=window_samples(opts.pop("window_s"), 0.05),
                         random_state=opts.pop("sampler_seed"),
                         **{k: v for k, v in opts.items() if k != "features"})
    assert {f.name: getattr(sem, f.name) for f in dataclasses.fields(sem)} == \
        {f.name: getattr(DisturbanceSEM(), f.name) for f in dataclasses.fields(sem)}
    assert _identify_config(defaults, 1) == IdentifyConfig(seed=1)
    hard = _options(dict(defaults, **{f"sem.{k}": v for k, v in EXPLICIT_MEAN_OPTIONS.items()}))
    assert {k: hard[k] for k in EXPLICIT_MEAN_OPTIONS} == EXPLICIT_MEAN_OPTIONS


def test_plant_family_keys_reach_identify():
    from scenarios.sweep.spec import SpecError, parse_spec
    from scenarios.sweep.tasks import _identify_config, expand

    raw = dict(seeds=[1], methods=["sem"], fixed={"identify": dict(plant="ode", mgr_scale=1.4, push_shape="step",
                                                                   torque_bias=0.02)},
               grid={"identify.stribeck_scale": [0.0, 2.0]})
    tasks = expand(parse_spec(raw), "v")
    cfg = _identify_config(tasks[1].params, 1)
    assert (cfg.plant, cfg.mgr_scale, cfg.push_shape, cfg.torque_bias, cfg.stribeck_scale) == ("ode", 1.4, "step",
                                                                                              0.02, 2.0)
    with pytest.raises(SpecError, match="identify.push_shape"):
        parse_spec(dict(seeds=[1], fixed={"identify.push_shape": "kick"}))
    # the config refuses what the spec refuses: one range, on the field
    from scenarios.identify import IdentifyConfig
    from scenarios.sweep.knobs import KnobError
    with pytest.raises(KnobError, match="push_shape"):
        IdentifyConfig(push_shape="kick")


def _reachable(graph: dict, start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo += sorted(graph.get(m, ()))
    return seen


def _unhashed(graph, root, files) -> list[str]:
    hashed = {f.relative_to(root).with_suffix("").as_posix().replace("/", ".").removesuffix(".__init__")
              for f in files}
    reached = _reachable(graph, "scenarios.sweep.tasks") | _reachable(graph, "scenarios.sweep.detection")
    return sorted(m for m in reached if not m.startswith(("scenarios.cli", "scenarios.report")) and m not in hashed)


def test_the_code_version_hashes_every_module_a_task_runs(monkeypatch):
    """A resumed sweep reuses a row only if the code that made it is unchanged (the journal's
    code_version): every module of ours that a task reaches, the command line and the
    presenters apart, must be among the hashed files.  Moving a protocol out of the list
    (as the layout change of issue 20 first did) fails here, not as a missing file."""
    from scenarios.sweep.tasks import source_files
    from tests.test_layers import ROOT, import_graph

    graph = import_graph(ROOT)
    assert _unhashed(graph, ROOT, source_files()) == []
    # planted: the protocols left out of the hashed files
    import scenarios.sweep.tasks as tasks

    monkeypatch.setattr(tasks, "_SCENARIO_SOURCES", tuple(n for n in tasks._SCENARIO_SOURCES if n != "protocols"))
    assert {"scenarios.protocols.families", "scenarios.protocols.ode_plant"} <= set(
        _unhashed(graph, ROOT, tasks.source_files()))
