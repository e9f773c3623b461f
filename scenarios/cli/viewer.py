"""``sea view``: the Rerun viewer as a child process that never outlives ``sea``.

The viewer binary (the one the ``rerun`` package ships) runs in a process group of its
own, started with a parent-death signal (``PR_SET_PDEATHSIG``: the kernel kills it if
``sea`` dies, SIGKILL included).  SIGINT, SIGTERM and SIGHUP to ``sea`` are passed on to
that group; ``sea`` waits for it (at most :data:`GRACE_S`, then SIGKILL) and exits
130 / 143 / 129 with one line (docs/cli.md section 6).
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

from .common import UsageError

__all__ = ["viewer_command", "check_port", "serve", "GRACE_S"]

#: Seconds the viewer has to exit after a signal before it is killed.
GRACE_S = 3.0
_PR_SET_PDEATHSIG = 1
_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}


def _binary() -> list[str]:
    """The viewer executable itself (``python -m rerun`` would put a Python process
    between ``sea`` and the server, which a parent-death signal does not reach)."""
    import importlib.util

    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.submodule_search_locations:
        exe = Path(list(spec.submodule_search_locations)[0]) / "rerun"
        if exe.is_file() and os.access(exe, os.X_OK):
            return [str(exe)]
    return [sys.executable, "-m", "rerun"]


def check_port(port: int) -> None:
    """A port the web viewer can listen on at 127.0.0.1 (0: any free port), found here in
    one line rather than by Rerun's server in many."""
    if not 0 <= port <= 65535:
        raise UsageError(f"--port must be 0-65535 (0: any free port), got {port}")
    if port == 0:
        return
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as a server does: TIME_WAIT is not taken
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise UsageError(f"--port {port}: cannot serve on 127.0.0.1:{port} ({exc.strerror}); pass another "
                             "port, or --port 0 for any free one") from None


def viewer_command(path: Path, *, web: bool, port: int = 9090) -> tuple[list[str], dict, str | None]:
    """The viewer's argv, its environment, and a note for stderr when the web viewer is
    chosen for want of a display.  Without a display no browser is started (``BROWSER``
    is ``true``): Rerun would otherwise launch one as its own child."""
    headless = not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    cmd, note = [*_binary(), str(path)], None
    env = dict(os.environ, BROWSER="true") if headless else dict(os.environ)
    if web or headless:
        if headless and not web:
            note = ("sea view: no display (neither DISPLAY nor WAYLAND_DISPLAY is set): serving the web viewer "
                    "on 127.0.0.1 instead; open the address it prints")
        cmd += ["--web-viewer", "--bind", "127.0.0.1"]
        if port != 9090:  # 0: any free port for both servers (Rerun prints the address)
            cmd += ["--web-viewer-port", str(port)] + (["--port", "0"] if port == 0 else [])
    return cmd, env, note


def _die_with_parent() -> None:  # in the child, between fork and exec
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the process group and the handlers remain
        pass


def serve(cmd: list[str], env: dict | None = None) -> int:
    """Run the viewer until it exits or ``sea`` gets SIGINT/SIGTERM/SIGHUP; returns the exit status."""
    got: list[int] = []

    def on_signal(signum, frame):
        got.append(signum)
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, on_signal) for s in _EXIT}
    try:
        child = subprocess.Popen(cmd, env=env, process_group=0, preexec_fn=_die_with_parent)
    except BaseException:
        for s, h in previous.items():
            signal.signal(s, h)
        raise
    try:
        return child.wait()
    except KeyboardInterrupt:
        signum = got[0] if got else signal.SIGINT
        _stop(child, signum)
        print(f"sea view: {signal.Signals(signum).name}, viewer stopped", file=sys.stderr)
        return _EXIT[signum]
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _stop(child: subprocess.Popen, signum: int) -> None:
    for s in (signum, signal.SIGKILL):
        try:
            os.killpg(child.pid, s)
        except ProcessLookupError:
            return
        try:
            child.wait(timeout=GRACE_S)
            return
        except subprocess.TimeoutExpired:
            continue
        except KeyboardInterrupt:  # a second signal while waiting: straight to SIGKILL
            continue
