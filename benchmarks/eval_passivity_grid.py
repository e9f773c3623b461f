"""Issue 19's planted grid: the passivity verdict against the physics check, every cell.

K_imp {0, 1, 3.5, 5, 8.5} x B_imp {0, 0.1, 0.3, 1.0} x feedforward {none, gp,
gp-sgn+tank, coulomb-overcomp 0.2, viscous-overcomp 0.2}, plus the 50 ms delayed field
at every K_imp, B_imp.  The physics check and the verdict's lean protocol are those of
``tests/scenarios/test_passivity_grid.py`` (which runs a subset).  The learned models
are classify's at seed 0 (made here, in memory) unless a classify out dir is given.

Prints one row per cell (physics, verdict, what decided) and the counts of false active
and missed active.  ``--c6``: instead, viscous-overcomp at K_imp 3.5, B_imp 0.1 over
beta_hat 0.06-0.14: which checks call it active (README C6).
Usage: python benchmarks/eval_passivity_grid.py [classify_dir or - [first words of feedforwards, comma-separated]]
| --c6
"""
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests package, for its physics check

from tests.scenarios.test_passivity_grid import cell, factories, physics, project_verdict  # noqa: E402

K_GRID = (0.0, 1.0, 3.5, 5.0, 8.5)
B_GRID = (0.0, 0.1, 0.3, 1.0)
NAMES = ("none", "gp", "gp-sgn+tank", "coulomb-overcomp 0.2", "viscous-overcomp 0.2", "delayed field -2 theta, 50 ms")


def _models(arg):
    if arg is not None:
        from learning import load_model

        d = Path(arg)
        return {"gp": (load_model(d / "model.npz"), None), "gp-sgn": (load_model(d / "model_sgn.npz"), None)}
    from scenarios.classify import ClassifyConfig, run_classify

    fits = run_classify(ClassifyConfig(seed=0)).fits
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


def main(argv):
    from testbed import Rig

    rig = Rig()
    if "--c6" in argv:
        c6(rig)
        return 0
    names = [n for n in NAMES if n.split()[0] in argv[2].split(",")] if len(argv) > 2 else NAMES
    made = factories(rig, _models(argv[1] if len(argv) > 1 and argv[1] != "-" else None))
    false_active, missed, rows = [], [], 0
    t0 = time.perf_counter()
    print("| feedforward | K_imp | B_imp | physics | verdict | decided by / physics |")
    print("|---|---|---|---|---|---|")
    for name in names:
        for K in K_GRID:
            for B in B_GRID:
                c = cell(rig, made[name], K, B)
                rows += 1
                phys = "active" if c["physics_active"] else "passive"
                ver = "active" if c["verdict_active"] else "passive"
                why = "; ".join(c["verdict"]["decided_by"]) if c["verdict_active"] else ""
                why += (" / " + "; ".join(c["physics"]["why"][:2])) if c["physics_active"] else ""
                flag = "" if phys == ver else (" **false active**" if ver == "active" else " **missed active**")
                print(f"| {name} | {K:g} | {B:g} | {phys} | {ver}{flag} | {why} |", flush=True)
                if c["verdict_active"] and not c["physics_active"]:
                    false_active.append((name, K, B))
                if c["physics_active"] and not c["verdict_active"]:
                    missed.append((name, K, B))
    print(f"\n{rows} cells in {time.perf_counter() - t0:.0f} s: {len(false_active)} false active {false_active}, "
          f"{len(missed)} missed active {missed}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
