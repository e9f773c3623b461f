"""Write errors end in seconds with one line and nothing left (issue 11, item 1).

The original report: ``sea run identify --quick`` into a 300 kB tmpfs waited forever
in Rerun's file sink.  Here on a real small tmpfs (mounted in the test; skipped only
where mounting is not permitted) and, everywhere, by injecting ENOSPC, EIO and EROFS
into each of a run's file writes.
"""
import errno
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import learning.files
from scenarios.cli.adapter import run_scenario
from scenarios.cli.registry import scenario

identify = scenario("identify")  # its experiment, options and presenter (scenarios.cli.registry)

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["--duration", "4", "--passes", "1"]


@pytest.fixture
def small_tmpfs(tmpfs):
    return tmpfs("300k")


def test_a_full_disk_ends_in_seconds_with_one_line(small_tmpfs):
    out = small_tmpfs / "x"
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", "--quick", "--out", str(out)],
                       env=dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl"), capture_output=True, text=True,
                       timeout=120)  # the bug: it never returned
    wall = time.perf_counter() - t0
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1, r.stderr
    assert len(lines) == 1 and "No space left on device (ENOSPC)" in lines[0] and "nothing written" in lines[0]
    assert wall < 60
    assert list(small_tmpfs.iterdir()) == []  # no out dir, no staging dir, no .tmp file
    assert shutil.disk_usage(small_tmpfs).used < 16 * 1024


def _fail_nth_write(monkeypatch, n: int, code: int) -> list:
    """Make the n-th atomic_write (0-based) raise OSError(code) while writing, as the kernel would."""
    calls = []
    real = learning.files.atomic_write

    def failing(path, write):
        calls.append(Path(path).name)
        if len(calls) - 1 == n:
            def broken(tmp):
                with open(tmp, "wb") as f:
                    f.write(b"partial")
                raise OSError(code, os.strerror(code))
            return real(path, broken)
        return real(path, write)

    for mod in ("learning.dataset", "scenarios.cli.common", "scenarios.report.recording"):
        monkeypatch.setattr(f"{mod}.atomic_write", failing)
    return calls


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO, errno.EROFS])
@pytest.mark.parametrize("n", [0, 1, 2, 3])  # dataset.npz, identification.png, recording.rrd, summary.json
def test_an_injected_write_error_is_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys, code, n):
    calls = _fail_nth_write(monkeypatch, n, code)
    out = tmp_path / "o"
    t0 = time.perf_counter()
    assert run_scenario(identify, [*QUICK, "--out", str(out)]) == 1
    assert time.perf_counter() - t0 < 60
    assert len(calls) == n + 1  # the write that failed was the last one tried
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"sea run identify: error: cannot write {out / calls[n]}: {os.strerror(code)} "
                   f"({errno.errorcode[code]}); nothing written"]
    assert list(tmp_path.iterdir()) == []
