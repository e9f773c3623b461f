"""Re-plant issue 22's eight hand-made defects, one at a time, in a scratch copy of the tree,
and run the tests aimed at each: every defect must make at least one test fail.

``python tools/replant_issue22.py`` (from the repository root, with the project's venv)
prints one line per defect: where, the failing-test count, and CAUGHT or SURVIVED; exit
status 1 if any survives or no longer applies (the code it patches moved: update the table).
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: (file, the text as it is, the defect, the tests to run) -- issue 22's table, in its order
DEFECTS = [
    ("learning/sem/sampler.py", "cols = pi.T.tolist() if matrix else None",
     "cols = pi.tolist() if matrix else None", "tests/learning/test_sem_mutants.py"),
    ("controllers/guard.py", "            g -= beta * theta_dot",
     "            g -= 0.0 * beta * theta_dot", "tests/controllers/test_guard_mutants.py"),
    ("testbed/torque_loop.py",
     "self._dtau += self.a * ((tau_s - self._tau_prev) * self.rate - self._dtau)",
     "self._dtau = (tau_s - self._tau_prev) * self.rate", "tests/testbed/test_torque_loop_mutants.py"),
    ("controllers/momentum.py", "p0 = 0.0, 0.0, p[0] if p else 0.0", "p0 = 0.0, 0.0, 0.0",
     "tests/controllers/test_momentum_mutants.py"),
    ("scenarios/sweep/detection.py", 'lambda th, thd: g * plant["mgr_Nm"] * np.sin(th)',
     'lambda th, thd: -g * plant["mgr_Nm"] * np.sin(th)', "tests/scenarios/test_detection_mutants.py"),
    ("testbed/identification.py", "ext_abs = np.abs(windows).mean(axis=1)",
     "ext_abs = np.abs(windows.mean(axis=1))", "tests/testbed/test_identification_mutants.py"),
    ("scenarios/cli/outdir.py", "if target.resolve() == cwd or target.resolve() in cwd.parents:",
     "if target.resolve() == cwd:", "tests/scenarios/test_outdir_mutants.py"),
    ("learning/potential.py", "lengthscale * 2.0 * _SQRT_PI_OVER_2", "lengthscale * _SQRT_PI_OVER_2",
     "tests/controllers/test_potential_mutants.py"),
]


def main() -> int:
    root = Path(__file__).resolve().parents[1]
    bad = 0
    with tempfile.TemporaryDirectory(prefix="replant-") as tmp:
        work = Path(tmp) / "tree"
        shutil.copytree(root, work, ignore=shutil.ignore_patterns(".git", ".venv", "results", "__pycache__"))
        for path, old, new, tests in DEFECTS:
            f = work / path
            text = f.read_text()
            if text.count(old) != 1:
                print(f"{path}: the planted line is not there once ({old!r}): update DEFECTS")
                bad += 1
                continue
            f.write_text(text.replace(old, new))
            run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider", tests],
                                 cwd=work, capture_output=True, text=True)
            f.write_text(text)
            if run.returncode not in (0, 1):  # an error before any test ran is no verdict
                print(f"{path}: pytest exited {run.returncode}: {run.stdout[-300:]}{run.stderr[-300:]}")
                bad += 1
                continue
            failed = len(re.findall(r"^FAILED ", run.stdout, flags=re.M))
            verdict = "CAUGHT" if failed else "SURVIVED"
            bad += not failed
            print(f"{path}: {new.strip()!r}: {failed} failed in {tests}: {verdict}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
