"""The engines of ``sea sweep``: serial, a local process pool, Ray; workers that end with the sweep.

Each runs :func:`scenarios.sweep.tasks.run_task` on every task and hands each row to
``on_row`` as it finishes (the sweep appends it to its journal; an exception there
stops the engine at once).  Pool workers ignore SIGINT (the sweep handles it), are
killed at once when the sweep is interrupted, and end themselves within
:data:`WATCHDOG_S` when the sweep is gone, SIGKILL included (docs/cli.md section 6).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable

from ..cli.common import UsageError
from .tasks import Task, run_task

__all__ = ["run_serial", "run_local", "run_ray", "ray_module", "WATCHDOG_S"]


def _error_row(task: Task, exc: BaseException) -> dict:
    return dict(key=task.key, kept=None, caught=None, auc=None, caught_at_95_kept=None, unperturbed=None,
                perturbed=None, roc=None, seconds=0.0, status="error",
                error=f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500])


def run_serial(tasks: list[Task], on_row: Callable[[Task, dict], None]) -> None:
    """Every task in this process, in order (the benchmark's serial reference)."""
    for t in tasks:
        on_row(t, run_task(t.as_dict()))


def run_local(tasks: list[Task], jobs: int, on_row: Callable[[Task, dict], None]) -> None:
    """A process pool of ``jobs`` workers (forkserver where available, else spawn)."""
    if jobs <= 1:
        return run_serial(tasks, on_row)
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(["scenarios.sweep.tasks", "scenarios.sweep.detection"])
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_start,
                               initargs=(os.getpid(),))
    try:
        futures = {pool.submit(run_task, t.as_dict()): t for t in tasks}
        for f in as_completed(futures):
            t = futures[f]
            try:
                row = f.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died: the task is an error row
                row = _error_row(t, exc)
            on_row(t, row)
    except BaseException:
        _kill_workers(pool)
        raise
    pool.shutdown(wait=True)


def _kill_workers(pool) -> None:
    """Stop at once: running tasks are not waited for (their rows are not in the journal)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.kill()
    for p in procs:
        p.join(timeout=2.0)


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _one_thread() -> None:
    for v in _THREAD_VARS:
        os.environ[v] = "1"


#: s between a worker's checks that the sweep that started it is still alive.
WATCHDOG_S = 0.5


def _alive(pid: int) -> bool:
    """``pid`` runs (a zombie, killed but not yet reaped by its parent, does not)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel whether the pid exists
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True


def _worker_start(sweep_pid: int) -> None:
    """In each pool worker: one BLAS thread; Ctrl-C is the sweep's to handle (the terminal
    sends it to the whole group); and the worker ends itself when ``sea sweep`` is gone,
    even after a SIGKILL (its parent may be the forkserver, not the sweep)."""
    _one_thread()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _watch(sweep_pid, os.getppid())


_watched: set[int] = set()


def _watch(sweep_pid: int, parent: int | None) -> None:
    """A daemon thread that ends this process when the sweep (or, if given, this process's
    parent: the sweep or the forkserver, which ends with it) is gone; once per process."""
    if sweep_pid in _watched:
        return
    _watched.add(sweep_pid)

    def watch():
        while True:
            time.sleep(WATCHDOG_S)
            if (parent is not None and os.getppid() != parent) or not _alive(sweep_pid):
                os._exit(1)

    threading.Thread(target=watch, name="sweep-watchdog", daemon=True).start()


def _ray_worker_start() -> None:
    """Ray's ``worker_process_setup_hook`` in a local Ray this sweep started: every worker
    ends with the sweep (Ray's own reaper took 15-45 s after a SIGKILL, measured here)."""
    _one_thread()
    _watch(int(os.environ["SEA_SWEEP_PID"]), None)


def ray_module():
    """Ray, or a UsageError that says how to install it."""
    try:
        import ray
    except ImportError:
        raise UsageError("--engine ray needs Ray, which is not installed: pip install .[cluster]") from None
    return ray


def run_ray(tasks: list[Task], jobs: int | None, address: str | None, on_row: Callable[[Task, dict], None]) -> None:
    """Ray's scheduler: ``ray.init(address)`` on a cluster, a local Ray with ``jobs``
    CPUs without an address (unless Ray is already initialised)."""
    ray = ray_module()
    started = not ray.is_initialized()
    if started:
        env = {v: "1" for v in _THREAD_VARS}
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = os.pathsep.join([root] + ([os.environ["PYTHONPATH"]] if os.environ.get(
            "PYTHONPATH") else []))
        kw = dict(address=address) if address else dict(num_cpus=jobs)
        runtime_env = {"env_vars": env}
        if not address:  # workers on this machine: they end with the sweep
            env["SEA_SWEEP_PID"] = str(os.getpid())
            runtime_env["worker_process_setup_hook"] = "scenarios.sweep.engines._ray_worker_start"
        ray.init(**kw, include_dashboard=False, log_to_driver=False, runtime_env=runtime_env)
    remote = ray.remote(num_cpus=1, max_retries=0)(run_task)
    pending = {remote.remote(t.as_dict()): t for t in tasks}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                t = pending.pop(ref)
                try:
                    row = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - a lost worker: an error row
                    row = _error_row(t, exc)
                on_row(t, row)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
