"""A sweep's aggregates: per cell (the swept parameters' values x method), statistics
over the seeds."""
from __future__ import annotations

import json

import numpy as np

from .tasks import Task

__all__ = ["aggregate"]


def _stats(values: list) -> dict:
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return dict(mean=None, p10=None, worst=None, n=0)
    return dict(mean=float(v.mean()), p10=float(np.percentile(v, 10)), worst=float(v.min()), n=int(v.size))


def aggregate(tasks: list[Task], rows: dict[str, dict], swept: list[str]) -> list[dict]:
    """Per cell (the swept parameters' values x method): mean, 10th percentile and
    worst of kept, caught, AUC and caught at 95 % kept over the seeds, the three
    worst seeds by caught, task and error counts."""
    cells: dict[str, dict] = {}
    for t in tasks:
        point = {k: t.params[k] for k in swept}
        name = json.dumps(dict(point, method=t.method), sort_keys=True)
        cell = cells.setdefault(name, dict(parameters=point, method=t.method, tasks=0, errors=0, done=0, rows=[]))
        cell["tasks"] += 1
        row = rows.get(t.key)
        if row is None:
            continue
        cell["done"] += 1
        cell["errors"] += row["status"] != "ok"
        if row["status"] == "ok":
            cell["rows"].append((t.seed, row))
    out = []
    for cell in cells.values():
        rs = cell.pop("rows")
        for m in ("kept", "caught", "auc", "caught_at_95_kept"):
            cell[m] = _stats([r[m] for _, r in rs])
        worst = sorted((r["caught"] if r["caught"] is not None else 2.0, s) for s, r in rs)[:3]
        cell["worst_seeds_by_caught"] = [dict(seed=s, caught=c if c <= 1 else None) for c, s in worst]
        out.append(cell)
    return out
