import os
import shutil
import subprocess

import pytest


@pytest.fixture
def tmpfs(tmp_path):
    """``tmpfs(size)``: a tmpfs of that size ("300k") mounted under tmp_path, unmounted
    after the test; skipped only where mounting is not permitted (it needs root)."""
    mounted = []

    def mount(size: str):
        mnt = tmp_path / f"mnt{len(mounted)}"
        mnt.mkdir()
        if os.geteuid() != 0 or shutil.which("mount") is None:
            pytest.skip("mounting a tmpfs needs root and mount(8)")
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)], capture_output=True,
                           text=True)
        if r.returncode != 0:
            pytest.skip(f"mounting a tmpfs is not permitted here: {r.stderr.strip()}")
        mounted.append(mnt)
        return mnt

    yield mount
    for mnt in mounted:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory, worker_id):
    """One `sea reproduce --quick` for the whole run: (out dir, summaries as their JSON files
    say).  Under pytest-xdist the first worker that needs it computes it under a file lock in
    the run's shared temp dir and the others read it (pytest-xdist's documented way to run a
    session fixture once); without xdist it runs here."""
    import json

    from filelock import FileLock

    from scenarios.cli.common import Progress, write_json
    from scenarios.report.reproduce import reproduce

    root = tmp_path_factory.getbasetemp()
    root = root if worker_id == "master" else root.parent
    out, done = root / "reproduce", root / "reproduce-summaries.json"
    with FileLock(str(root / "reproduce.lock")):
        if not done.is_file():
            write_json(done, reproduce(out, quick=True, seed=0, progress=Progress("test", enabled=False)))
    return out, json.loads(done.read_text())
