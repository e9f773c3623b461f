"""``sea sweep`` keeps a user's files and its own results (issue 17, defects 2, 3, 9).

A sweep pointed at a home folder or at another run's results mixed its files into
them (and so made them look like sea output); on a full disk it computed every task
and then lost them; a 30,000-task spec started at once and a 30-million-task dry run
did not end.
"""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

import scenarios.cli.sweep
import scenarios.sweep.journal
import scenarios.sweep.spec
from scenarios.cli.outdir import StagedDir
from scenarios.cli.sweep import main

SPEC = """\
methods = ["residual-threshold"]
seeds = [500, 501]
[fixed]
identify.duration = 10.0
"""


def _sweep(capsys, *argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "spec.toml"
    p.write_text(SPEC)
    return p


def _home(tmp_path) -> Path:
    home = tmp_path / "home"
    (home / "Documents").mkdir(parents=True)
    (home / ".bashrc").write_text("alias ll='ls -l'")
    (home / "Documents" / "thesis.tex").write_text("years")
    return home


def _listing(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() if p.is_file() else None for p in sorted(d.rglob("*"))}


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_home_folder_is_refused_and_untouched(tmp_path, spec, capsys, overwrite):
    home = _home(tmp_path)
    before = _listing(home)
    rc, _, err = _sweep(capsys, spec, "--out", home, "--jobs", "1", *(["--overwrite"] if overwrite else []))
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert ("no sea run wrote" if overwrite else "not empty") in err
    assert _listing(home) == before  # no journal, table or figure mixed in
    assert sorted(p.name for p in tmp_path.iterdir()) == ["home", "spec.toml"]  # no working folder


def test_another_runs_results_are_refused_then_replaced_whole_with_overwrite(tmp_path, spec, capsys):
    run = tmp_path / "identify"
    with StagedDir(run, what="sea run identify") as d:
        (d / "summary.json").write_text('{"the": "identify run"}')
    rc, _, err = _sweep(capsys, spec, "--out", run, "--jobs", "1")
    assert rc == 2 and "not empty" in err
    assert json.loads((run / "summary.json").read_text()) == {"the": "identify run"}
    rc, _, err = _sweep(capsys, spec, "--out", run, "--jobs", "1", "--overwrite")
    assert rc == 0, err
    assert "cells" in json.loads((run / "summary.json").read_text())  # a sweep's folder now, whole
    names = {p.name for p in run.iterdir()}
    assert {".sea-output", "journal.jsonl", "results.csv", "summary.json"} <= names
    assert all(n.endswith(".png") for n in names - {".sea-output", "journal.jsonl", "results.csv", "summary.json"})


def test_a_finished_sweep_can_then_be_overwritten_by_a_run(tmp_path, spec, capsys):
    """A sweep folder is proven sea output as a whole (its journal by name)."""
    out = tmp_path / "sw"
    assert _sweep(capsys, spec, "--out", out, "--jobs", "1")[0] == 0
    with StagedDir(out, overwrite=True, what="test") as d:
        (d / "new").write_text("1")
    assert sorted(p.name for p in out.iterdir()) == [".sea-output", "new"]


def test_the_first_failed_journal_write_stops_the_sweep(tmp_path, spec, capsys, monkeypatch):
    real, calls = scenarios.sweep.journal.append_journal, []

    def full_on_second(path, row):
        calls.append(row["key"])
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, row)

    monkeypatch.setattr(scenarios.cli.sweep, "append_journal", full_on_second)
    four = spec.read_text().replace("seeds = [500, 501]", "seeds = [500, 501, 502, 503]")
    spec.write_text(four)
    rc, _, err = _sweep(capsys, spec, "--out", tmp_path / "sw", "--jobs", "1")
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and "No space left on device (ENOSPC)" in lines[0]
    assert len(calls) == 2  # stopped at the failed write, not after every task
    journal = next(tmp_path.glob(".sw.sweep-*/journal.jsonl"))
    assert "1 finished task kept in" in lines[0] and str(journal) in lines[0]
    rows = [json.loads(x) for x in journal.read_text().splitlines()]
    assert [r["key"] for r in rows] == calls[:1] and rows[0]["status"] == "ok"
    assert not (tmp_path / "sw").exists()


@pytest.fixture
def full_tmpfs(tmpfs):
    """A 64 kB tmpfs, filled up."""
    mnt = tmpfs("64k")
    fd = os.open(mnt / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        while True:
            os.write(fd, b"\0" * 4096)
    except OSError:
        pass
    finally:
        os.close(fd)
    return mnt


def test_a_full_disk_ends_the_sweep_at_its_first_task(full_tmpfs, spec, capsys):
    four = spec.read_text().replace("seeds = [500, 501]", "seeds = [500, 501, 502, 503]")
    spec.write_text(four)
    rc, _, err = _sweep(capsys, spec, "--out", full_tmpfs / "sw", "--jobs", "1")
    lines = err.strip().splitlines()
    assert rc in (1, 2) and len(lines) == 1, err  # 2: the working folder itself could not be made
    assert "No space left on device" in lines[0] or "cannot write" in lines[0]
    assert sorted(p.name for p in full_tmpfs.iterdir()) == ["filler"]  # nothing half-written left


def test_a_huge_sweep_is_refused_with_its_estimate(tmp_path, capsys):
    spec = tmp_path / "huge.toml"
    spec.write_text('methods = ["sem"]\nseeds = {first = 0, count = 30000}\n')
    rc, _, err = _sweep(capsys, spec, "--out", tmp_path / "sw")
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "30,000 tasks" in err and "--allow-large" in err
    assert list(tmp_path.iterdir()) == [spec]


def test_a_thirty_million_task_dry_run_counts_without_listing(tmp_path, capsys, monkeypatch):
    def no_listing(*a, **k):
        raise AssertionError("the dry run listed the tasks")

    monkeypatch.setattr(scenarios.cli.sweep, "expand", no_listing)
    monkeypatch.setattr(scenarios.sweep.spec, "_points", no_listing)
    spec = tmp_path / "huge.toml"
    spec.write_text('methods = ["sem", "student-t", "momentum-gp"]\nseeds = {first = 0, count = 1000}\n'
                    "[grid]\nidentify.push_amplitude = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]\n"
                    "identify.torque_noise = [0.001, 0.002, 0.003, 0.004, 0.005, 0.006, 0.007, 0.008, 0.009, 0.01]\n"
                    "[random]\nsamples = 10\nidentify.friction_scale = [1.0, 3.0]\n")
    rc, out, _ = _sweep(capsys, spec, "--dry-run")
    assert rc == 0 and out.startswith(f"sea sweep: {3 * 1000 * 10 * 10 * 10} tasks, estimated ")
