"""Hash the 1-DOF results, to compare two trees bit for bit (issue 21 item 2).

``python tools/hash_results.py OUT.json [identify zero stiffness passivity]`` runs
``run_identify(IdentifyConfig(seed=3))`` and the zero-impedance, stiffness and passivity
scenarios at their defaults and writes, per scenario, a SHA-256 over every array (dtype,
shape, bytes) and every scalar (repr) of the result, and each leaf's own digest, so that
two trees' files can be diffed leaf by leaf (run it in each, e.g. with PYTHONPATH set to
the other clone).  Wall-clock timings inside results (classify's ``timing``) differ
between any two runs.
"""
import dataclasses, hashlib, json, sys, time
import numpy as np

#: Trajectory.f_hand: new on branch arm3 (a tip hand's force), None for the 1-DOF hand
NEW_FIELDS = {"f_hand"}

def walk(x, h, path, out):
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        h.update(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
        out[path] = hashlib.sha256(a.tobytes()).hexdigest()[:12]
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        for f in dataclasses.fields(x):
            if f.name in NEW_FIELDS and getattr(x, f.name) is None:
                continue  # a field the branch adds (None on the actuator): stated, not hashed
            walk(getattr(x, f.name), h, f"{path}.{f.name}", out)
    elif isinstance(x, dict):
        for k in sorted(x, key=str):
            walk(x[k], h, f"{path}[{k}]", out)
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            walk(v, h, f"{path}[{i}]", out)
    elif isinstance(x, (int, float, str, bool, type(None))):
        h.update(repr(x).encode()); out[path] = repr(x)
    else:
        h.update(type(x).__name__.encode()); out[path] = "type:" + type(x).__name__

def digest(obj):
    h, out = hashlib.sha256(), {}
    walk(obj, h, "", out)
    return h.hexdigest(), out

def result_of(name: str):
    """The scenario's result object, as the comparison sees it."""
    if name == "identify":
        from scenarios.identify import IdentifyConfig, run_identify
        r = run_identify(IdentifyConfig(seed=3))
        return dict(traj=r.traj, samples=r.samples, dataset=r.dataset)
    if name == "zero":
        from scenarios.zero_impedance import ZeroImpedanceConfig, run_zero_impedance
        r = run_zero_impedance(ZeroImpedanceConfig())
        return dict(runs=r.runs, variants=r.variants)
    if name == "stiffness":
        from scenarios.stiffness import StiffnessConfig, run_stiffness
        r = run_stiffness(StiffnessConfig())
        return dict(runs=r.runs, variants=r.variants)
    if name == "passivity":
        from scenarios.passivity import PassivityConfig, run_passivity
        return run_passivity(PassivityConfig())
    raise SystemExit(f"unknown scenario {name!r}: use identify, zero, stiffness, passivity")


def main(argv: list[str]) -> None:
    if not argv:
        raise SystemExit("usage: python tools/hash_results.py OUT.json [identify zero stiffness passivity]")
    res = {}
    for name in argv[1:] or ["identify", "zero", "stiffness", "passivity"]:
        t0 = time.time()
        d, parts = digest(result_of(name))
        res[name] = dict(sha256=d, n_leaves=len(parts), parts=parts, seconds=round(time.time() - t0, 1))
        print(name, d, len(parts), res[name]["seconds"], flush=True)
    with open(argv[0], "w") as f:
        json.dump(res, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1:])
