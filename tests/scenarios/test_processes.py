"""No process outlives ``sea`` (issue 17, defects 4-7).

``sea view --web`` and ``sea sweep`` are killed with SIGTERM, SIGINT and SIGKILL; 5 s
later no process that descends from them is alive.  Descendants are found by a tag in
their environment (every child inherits it, also after it is re-parented to init),
not by the process tree, which a killed parent no longer shows.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = """\
methods = ["residual-threshold"]
seeds = {first = 500, count = 40}
[fixed]
identify.duration = 10.0
"""


def _tagged(tag: str) -> list[int]:
    """PIDs of live processes whose environment holds ``SEA_TEST_TAG=tag``."""
    found = []
    needle = f"SEA_TEST_TAG={tag}".encode()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            env = (d / "environ").read_bytes()
            state = next((ln for ln in (d / "status").read_text().splitlines() if ln.startswith("State:")), "")
        except OSError:
            continue
        if needle in env.split(b"\0") and "Z" not in state.split()[1:2]:
            found.append(int(d.name))
    return found


def _start(argv: list[str], tag: str, cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl", SEA_TEST_TAG=tag)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.Popen([sys.executable, "-m", "scenarios.cli", *argv], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(cond, timeout: float) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(0.1)
    return False


def _kill_and_check(p: subprocess.Popen, tag: str, sig: int) -> str:
    p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail(f"sea did not stop within 30 s of {signal.Signals(sig).name}")
    time.sleep(5.0)
    alive = _tagged(tag)
    for pid in alive:  # leave nothing behind even when the test fails
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert alive == [], f"alive 5 s after {signal.Signals(sig).name}: {alive}"
    return err


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("proc") / "identify"
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", "identify", "--quick", "--out", str(out)],
                       env=dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl"), capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGKILL])
def test_sea_view_leaves_no_server(recording, tmp_path, sig):
    tag = uuid.uuid4().hex
    p = _start(["view", "--web", "--port", "0", str(recording)], tag, tmp_path)
    # the server is up when it has a process of its own (the viewer binary)
    assert _wait_for(lambda: len(_tagged(tag)) >= 2, 60), "the viewer did not start"
    time.sleep(1.0)
    err = _kill_and_check(p, tag, sig)
    expected = {signal.SIGTERM: 143, signal.SIGINT: 130, signal.SIGHUP: 129, signal.SIGKILL: -9}[sig]
    assert p.returncode == expected
    if sig != signal.SIGKILL:
        assert err.strip().splitlines()[-1] == f"sea view: {signal.Signals(sig).name}, viewer stopped"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_sea_sweep_leaves_no_worker(tmp_path, sig):
    tag = uuid.uuid4().hex
    (tmp_path / "spec.toml").write_text(SPEC)
    p = _start(["sweep", "spec.toml", "--out", "out", "--jobs", "2"], tag, tmp_path)
    # the pool is up: the sweep, the forkserver and two workers
    assert _wait_for(lambda: len(_tagged(tag)) >= 4, 120), "the pool did not start"
    assert _wait_for(lambda: any(tmp_path.glob(".out.sweep-*/journal.jsonl")), 120), "no task finished"
    t0 = time.monotonic()
    err = _kill_and_check(p, tag, sig)
    if sig != signal.SIGKILL:
        assert p.returncode == {signal.SIGTERM: 143, signal.SIGINT: 130}[sig]
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sea sweep: interrupted, ") and "resume" in lines[0]
        assert time.monotonic() - t0 < 5.0 + 5.0  # it stopped in seconds (5 s of them the wait above)
