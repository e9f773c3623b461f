"""Issue 19's planted grid: the passivity verdict against the physics check, every cell.

K_imp {0, 1, 3.5, 5, 8.5} x B_imp {0, 0.1, 0.3, 1.0} x feedforward {none, gp,
gp-sgn+tank, coulomb-overcomp 0.2, viscous-overcomp 0.2}, plus the 50 ms delayed field
at every K_imp, B_imp.  The physics check and the verdict's lean protocol are those of
``tests/scenarios/test_passivity_grid.py`` (which runs a subset).  The learned models
are classify's at seed 0 (made here, in memory, or saved under the cache's directory)
unless a classify out dir is given.

Prints one row per cell (physics, verdict, what decided), the counts of false active
and missed active, and the grid as the table of docs/passivity.md.  ``--c6``: instead,
viscous-overcomp at K_imp 3.5, B_imp 0.1 over beta_hat 0.06-0.14: which checks call it
active (README C6).

The grid is CPU heavy (120 cells, 10-40 s each): ``--cache FILE`` keeps each cell's
physics and verdict halves in a JSON file as they finish, so a run can be stopped and
resumed, and ``--redo physics|verdict`` recomputes one half (after a change to it)
while the other is read back.

Usage: python benchmarks/eval_passivity_grid.py [--classify DIR] [--only NAME,...] [--cache FILE]
       [--redo physics|verdict] [--k 0,1] [--b 0,0.1] | --c6
"""
import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests package, for its physics check

from tests.scenarios.test_passivity_grid import factories, physics, project_verdict  # noqa: E402

K_GRID = (0.0, 1.0, 3.5, 5.0, 8.5)
B_GRID = (0.0, 0.1, 0.3, 1.0)
NAMES = ("none", "gp", "gp-sgn+tank", "coulomb-overcomp 0.2", "viscous-overcomp 0.2", "delayed field -2 theta, 50 ms")


def _models(classify_dir, cache):
    from learning import load_model

    if classify_dir is None and cache is not None and (cache.parent / "grid_model.npz").exists():
        classify_dir, names = cache.parent, ("grid_model.npz", "grid_model_sgn.npz")
    else:
        names = ("model.npz", "model_sgn.npz")
    if classify_dir is not None:
        d = Path(classify_dir)
        return {"gp": (load_model(d / names[0]), None), "gp-sgn": (load_model(d / names[1]), None)}
    from scenarios.classify import ClassifyConfig, run_classify

    fits = run_classify(ClassifyConfig(seed=0)).fits
    if cache is not None:
        from learning import save_model

        save_model(cache.parent / "grid_model.npz", fits["nominal"].gp)
        save_model(cache.parent / "grid_model_sgn.npz", fits["augmented"].gp)
    return {"gp": (fits["nominal"].gp, None), "gp-sgn": (fits["augmented"].gp, None)}


#: beta_hat (N m s/rad) of viscous-overcomp scanned for README C6.
C6_BETAS = (0.06, 0.07, 0.08, 0.09, 0.095, 0.10, 0.105, 0.11, 0.12, 0.14)


def c6(rig) -> None:
    """Per beta_hat: the physics check and each of the verdict's checks at K_imp 3.5, B_imp 0.1."""
    from controllers import ViscousOvercompensation

    print("| beta_hat | physics | verdict | dissipation inequality | output-strict | ring-downs, releases |")
    print("|---|---|---|---|---|---|")
    for b in C6_BETAS:
        def make(b=b):
            return ViscousOvercompensation(b)

        phys = physics(rig, make, 3.5, 0.1)["active"]
        v = project_verdict(rig, make, 3.5, 0.1)
        fails = [k for k, ok in v["checks"].items() if not ok]

        def word(active):
            return "active" if active else "passive"

        print(f"| {b:g} | {word(phys)} | {word(not v['passive'])} | {word(any('dissipation' in k for k in fails))} | "
              f"{word(any('output-strict' in k for k in fails))} | "
              f"{word(any('ring-down' in k or 'release' in k for k in fails))} |", flush=True)


def _half(cache: dict, path, key: str, redo: bool, compute):
    if key not in cache or redo:
        t0 = time.perf_counter()
        cache[key] = compute()
        cache[key]["seconds"] = time.perf_counter() - t0
        if path is not None:
            tmp = path.with_suffix(".tmp")
            tmp.write_text(json.dumps(cache, default=float))
            tmp.replace(path)
    return cache[key]


def _json_verdict(v: dict) -> dict:
    return dict(passive=bool(v["passive"]), decided_by=list(v["decided_by"]), saturated_steps=int(v["saturated_steps"]),
                worst_wall_DI=float(v["worst_wall_DI"]))


def table(results: dict, names) -> str:
    """The grid as docs/passivity.md's table: physics / verdict per cell."""
    lines = ["| feedforward | K_imp | B_imp 0 | 0.1 | 0.3 | 1.0 |", "|---|---|---|---|---|---|"]
    for name in names:
        for i, K in enumerate(K_GRID):
            row = []
            for B in B_GRID:
                c = results.get((name, K, B))
                if c is None:
                    row.append("")
                    continue
                p, v = ("A" if c[0] else "P"), ("A" if c[1] else "P")
                row.append(f"{p} / {v}" + ("" if p == v else (" **FA**" if v == "A" else " **MA**")))
            lines.append(f"| {name if i == 0 else ''} | {K:g} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv):
    from testbed import Rig

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--c6", action="store_true")
    ap.add_argument("--classify", default=None, help="classify out dir with model.npz, model_sgn.npz")
    ap.add_argument("--only", default=None, help="first words of feedforwards, comma-separated")
    ap.add_argument("--cache", type=Path, default=None, help="JSON file of per-cell results (resumable)")
    ap.add_argument("--redo", choices=("physics", "verdict"), action="append", default=[])
    ap.add_argument("--k", default=None, help="K_imp values, comma-separated (default the grid's)")
    ap.add_argument("--b", default=None, help="B_imp values, comma-separated (default the grid's)")
    a = ap.parse_args(argv[1:])
    rig = Rig()
    if a.c6:
        c6(rig)
        return 0
    names = [n for n in NAMES if n.split()[0] in a.only.split(",")] if a.only else list(NAMES)
    ks = [float(x) for x in a.k.split(",")] if a.k else K_GRID
    bs = [float(x) for x in a.b.split(",")] if a.b else B_GRID
    cache = json.loads(a.cache.read_text()) if a.cache is not None and a.cache.exists() else {}
    made = factories(rig, _models(a.classify, a.cache) if any(n.startswith("gp") for n in names) else None)
    false_active, missed, results = [], [], {}
    t0 = time.perf_counter()
    print("| feedforward | K_imp | B_imp | physics | verdict | decided by / physics |")
    print("|---|---|---|---|---|---|")
    for name in names:
        for K in ks:
            for B in bs:
                key = f"{name}|{K:g}|{B:g}"
                ph = _half(cache, a.cache, "physics|" + key, "physics" in a.redo,
                           lambda: {k: v for k, v in physics(rig, made[name], K, B).items()})
                ve = _half(cache, a.cache, "verdict|" + key, "verdict" in a.redo,
                           lambda: _json_verdict(project_verdict(rig, made[name], K, B)))
                pa, va = bool(ph["active"]), not ve["passive"]
                results[(name, K, B)] = (pa, va)
                why = "; ".join(ve["decided_by"]) if va else ""
                why += (" / " + "; ".join(ph["why"][:2])) if pa else ""
                flag = "" if pa == va else (" **false active**" if va else " **missed active**")
                print(f"| {name} | {K:g} | {B:g} | {'active' if pa else 'passive'} | "
                      f"{'active' if va else 'passive'}{flag} | {why} |", flush=True)
                if va and not pa:
                    false_active.append((name, K, B))
                if pa and not va:
                    missed.append((name, K, B))
    print(f"\n{len(results)} cells in {time.perf_counter() - t0:.0f} s: {len(false_active)} false active "
          f"{false_active}, {len(missed)} missed active {missed}\n")
    print(table(results, names))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
