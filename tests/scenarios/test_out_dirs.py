"""Output directories as one unit (issue 11, item 4): staged beside the target and
renamed into place, non-empty targets refused unless --overwrite (which replaces them
whole), failed and interrupted runs leave nothing, stale staging dirs are cleaned."""
import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli.adapter import run_scenario
from scenarios.cli.registry import scenario
from scenarios.cli.common import UsageError
from scenarios.cli.outdir import MARKER, StagedDir, clean_stale

identify = scenario("identify")  # its experiment, options and presenter (scenarios.cli.registry)

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["--duration", "4", "--passes", "1"]


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl")


def _default_sigint():
    """In the child before exec: SIGINT as a terminal gives it. A shell's background job
    (`cmd &` without job control) inherits SIGINT ignored, and Python then installs no
    KeyboardInterrupt handler, so the run would go on to the end."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_a_run_appears_whole_and_nothing_else_is_left(tmp_path):
    out = tmp_path / "a" / "b"
    assert run_scenario(identify, [*QUICK, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [MARKER, "dataset.npz", "identification.png", "recording.rrd", "summary.json"])
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["b"]  # no staging dir left beside it


def test_a_non_empty_out_dir_is_refused_naming_overwrite(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "model.npz").write_bytes(b"a classify run's model")
    (out / "summary.json").write_text("{}")
    assert run_scenario(identify, [*QUICK, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--overwrite" in err[0] and "not empty" in err[0]
    assert sorted(p.name for p in out.iterdir()) == ["model.npz", "summary.json"]  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_overwrite_replaces_a_previous_run_whole(tmp_path):
    out = tmp_path / "o"
    with StagedDir(out, what="an earlier run") as staged:
        (staged / "model.npz").write_bytes(b"old")
    assert run_scenario(identify, [*QUICK, "--out", str(out), "--overwrite"]) == 0
    assert not (out / "model.npz").exists()  # no mix of two runs' files
    assert (out / "summary.json").is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_overwrite_refuses_a_directory_that_is_not_sea_output(tmp_path, capsys):
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    assert run_scenario(identify, [*QUICK, "--out", str(out), "--overwrite"]) == 2
    assert "no sea run wrote" in capsys.readouterr().err
    assert (out / "thesis.tex").read_text() == "years of work"


def test_an_empty_existing_dir_is_used(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    assert run_scenario(identify, [*QUICK, "--out", str(out)]) == 0
    assert (out / "summary.json").is_file()


def test_a_failed_run_leaves_nothing_not_even_the_parents_it_made(tmp_path, monkeypatch, capsys):
    def boom(result, out, progress=None):
        (out / "dataset.npz").write_bytes(b"half")
        raise RuntimeError("presenter failed")

    monkeypatch.setattr(identify.report, "present", boom)
    assert run_scenario(identify, [*QUICK, "--out", str(tmp_path / "new" / "o")]) == 1
    assert capsys.readouterr().err.strip() == "sea run identify: failed: RuntimeError: presenter failed"
    assert list(tmp_path.iterdir()) == []


def test_two_runs_into_one_dir_the_second_fails_and_leaves_nothing(tmp_path):
    out = tmp_path / "o"
    a, b = StagedDir(out, what="a"), StagedDir(out, what="b")
    ta, tb = a.__enter__(), b.__enter__()  # both started while o did not exist
    (ta / "from_a").write_text("a")
    (tb / "from_b").write_text("b")
    a.__exit__(None, None, None)  # a finishes first
    with pytest.raises(UsageError, match="written by another run meanwhile"):
        b.__exit__(None, None, None)
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "from_a"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_stale_staging_dirs_are_removed_live_ones_kept(tmp_path):
    dead = tmp_path / ".o.tmp-dead"
    dead.mkdir()
    (dead / ".lock").write_text("")
    (dead / "dataset.npz").write_bytes(b"0")
    live = tmp_path / ".o.tmp-live"
    live.mkdir()
    fd = os.open(live / ".lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)  # as a running sea holds it
    try:
        assert clean_stale(tmp_path, "o") == [dead]
        assert live.is_dir() and not dead.exists()
        assert run_scenario(identify, [*QUICK, "--out", str(tmp_path / "o")]) == 0
        assert sorted(p.name for p in tmp_path.iterdir()) == [".o.tmp-live", "o"]
    finally:
        os.close(fd)


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("delay", [0.05, 0.5])  # inside the run's (lazy) imports, and in the simulation
def test_an_interrupted_run_says_one_line_and_writes_nothing(tmp_path, sig, status, delay):
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "run", "identify", "--duration", "120",
                          "--out", str(out)], cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True,
                         preexec_fn=_default_sigint)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".o.tmp-*")) and time.monotonic() < deadline:
        time.sleep(0.05)  # the staging dir appears once the arguments are checked, just before the run
    assert list(tmp_path.glob(".o.tmp-*")), "the run never started"
    time.sleep(delay)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    assert err.strip().splitlines() == ["sea run identify: interrupted, nothing written"]
    assert list(tmp_path.iterdir()) == []


def test_reproduce_refuses_a_non_empty_out_dir_before_running(tmp_path):
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "REPORT.md").write_text("old")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "reproduce", "--quick", "--out", str(tmp_path / "r")],
                       cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--overwrite" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 30  # refused before any scenario runs (a quick reproduce takes minutes)
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["REPORT.md"]


def test_after_sigkill_the_next_run_removes_the_dead_staging_dir(tmp_path):
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "run", "identify", "--duration", "120",
                          "--out", str(out)], cwd=tmp_path, env=_env(), stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".o.tmp-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    p.kill()  # SIGKILL: no handler runs, the staging dir stays
    p.wait(timeout=30)
    (dead,) = tmp_path.glob(".o.tmp-*")
    assert not out.exists()  # but nothing appeared under the target's name
    assert run_scenario(identify, [*QUICK, "--out", str(out)]) == 0
    assert not dead.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def _sea_executable() -> list[str]:
    """The installed ``sea`` (its console script is what a user starts), else the module."""
    exe = Path(sys.executable).with_name("sea")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "scenarios.cli"]


def _catches_sigterm(pid: int) -> bool:
    """The process has a SIGTERM handler: sea's first instruction has run (Python itself
    installs none for SIGTERM)."""
    try:
        line = next(x for x in Path(f"/proc/{pid}/status").read_text().splitlines() if x.startswith("SigCgt:"))
    except (OSError, StopIteration):
        return False
    return bool(int(line.split()[1], 16) & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("delay", [0.0, 0.05, 0.1, 0.2, 0.3, 0.5])
def test_a_signal_during_start_up_is_one_line_and_its_status(tmp_path, sig, status, delay):
    """Issue 17 defect 7: in the first 0.4 s (the imports) SIGINT printed tracebacks of
    8-34 lines and SIGTERM killed with no message.  Timed from sea's first instruction
    (its SIGTERM handler is in place), since the interpreter's own start before it (30-50
    ms on a quiet machine, more under load) is out of reach (docs/cli.md section 1)."""
    p = subprocess.Popen([*_sea_executable(), "run", "identify", "--quick", "--out", str(tmp_path / "o")],
                         cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    t0 = time.monotonic()
    while not _catches_sigterm(p.pid) and p.poll() is None and time.monotonic() - t0 < 30:
        time.sleep(0.002)
    time.sleep(delay)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    assert len(err.strip().splitlines()) == 1 and err.strip().endswith("interrupted, nothing written"), err
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_the_interpreter_swallows_prints_nothing_else_goes_on(monkeypatch):
    """The unraisable hook sea installs with its signal handlers: after a flagged signal, a
    KeyboardInterrupt raised inside a finaliser or an import lock's callback (which the
    interpreter swallows and would print as 'Exception ignored in ...') is not printed;
    before a signal, and any other exception at any time, reaches the interpreter's hook."""
    import types

    from scenarios.cli import adapter

    seen = []

    def unraisable(exc_type):
        return types.SimpleNamespace(exc_type=exc_type, exc_value=exc_type(), exc_traceback=None,
                                     err_msg=None, object=None)

    monkeypatch.setattr(adapter, "_signal_seen", 0)
    adapter.quiet_swallowed_interrupt(unraisable(KeyboardInterrupt), fallback=seen.append)
    assert len(seen) == 1  # no signal flagged: not ours to hide
    monkeypatch.setattr(adapter, "_signal_seen", signal.SIGINT)
    adapter.quiet_swallowed_interrupt(unraisable(KeyboardInterrupt), fallback=seen.append)
    assert len(seen) == 1  # the flagged interrupt: silent
    adapter.quiet_swallowed_interrupt(unraisable(ValueError), fallback=seen.append)
    assert len(seen) == 2 and seen[-1].exc_type is ValueError
