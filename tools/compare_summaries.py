"""Compare two `sea reproduce` out dirs summary by summary (issue 20: "`sea reproduce --quick`
summaries are identical before and after").

``python tools/compare_summaries.py BEFORE AFTER`` reads every ``*/summary.json`` under
BEFORE and the same file under AFTER and prints, per scenario, "identical" or each leaf that
differs (path: before vs after).  Leaves that differ between any two runs are skipped: wall
times (any key with "time" in it, ``seconds``, ``timing``), package versions, and paths that
point into the out dir itself (the same relative path under either root).  Exit status 1
when anything differs, 2 on a missing or unreadable out dir.  Run the older tree with
PYTHONPATH set to its checkout (git worktree), e.g.
``PYTHONPATH=/tmp/old python -m scenarios.cli reproduce --quick --out /tmp/before``.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

SKIP_KEYS = {"versions", "timing", "seconds"}


def differences(a, b, roots: tuple[str, str], path: str = "") -> list[tuple[str, str]]:
    """(leaf path, 'before vs after') for every leaf of two JSON values that differs."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k in SKIP_KEYS or "time" in k:
                continue
            if k not in a or k not in b:
                out.append((f"{path}/{k}", "only in " + ("after" if k not in a else "before")))
            else:
                out += differences(a[k], b[k], roots, f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [(path, f"{len(a)} items vs {len(b)}")]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, roots, f"{path}[{i}]")]
    if isinstance(a, str) and isinstance(b, str) and a.startswith(roots[0]) and b.startswith(roots[1]):
        a, b = a[len(roots[0]):], b[len(roots[1]):]  # a file inside each out dir: compare where it sits
    return [] if a == b else [(path, f"{a!r} vs {b!r}")]


def compare(before: Path, after: Path) -> dict[str, list[tuple[str, str]]]:
    """Scenario name -> its differences (a scenario missing under ``after`` is one)."""
    roots = (str(before.resolve()), str(after.resolve()))
    out = {}
    for f in sorted(before.glob("*/summary.json")):
        other = after / f.parent.name / "summary.json"
        out[f.parent.name] = (differences(json.loads(f.read_text()), json.loads(other.read_text()), roots)
                              if other.is_file() else [("", "no summary.json under the second out dir")])
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 3 or not all(Path(p).is_dir() for p in argv[1:]):
        print("usage: python tools/compare_summaries.py BEFORE_OUT_DIR AFTER_OUT_DIR (two sea reproduce out dirs)",
              file=sys.stderr)
        return 2
    result = compare(Path(argv[1]), Path(argv[2]))
    for name, diffs in result.items():
        print(f"{name}: " + ("identical" if not diffs else f"{len(diffs)} differences"))
        for p, m in diffs:
            print(f"  {p}: {m[:160]}")
    return 1 if any(result.values()) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
