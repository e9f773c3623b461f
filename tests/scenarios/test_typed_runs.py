"""Every scenario as a typed run: ``run_NAME(NAMEConfig) -> result`` with no files written,
configs that refuse bad input when built, and no import circle between modules."""
import ast
from pathlib import Path

import numpy as np
import pytest

from scenarios.classify import ClassifyConfig, run_classify
from scenarios.common import UsageError
from scenarios.identify import IdentifyConfig, run_identify
from scenarios.passivity import PassivityConfig, run_passivity
from scenarios.stiffness import StiffnessConfig, run_stiffness
from scenarios.zero_impedance import ZeroImpedanceConfig, run_zero_impedance

ROOT = Path(__file__).resolve().parents[2]


def test_run_identify(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written, here or anywhere relative
    r = run_identify(IdentifyConfig(seed=3, duration=8.0, passes=1))
    assert len(r.samples.t) == 160 and r.dataset.n_samples == 160
    assert r.traj.theta.max() > 1.2 and r.traj.theta.min() < -1.2
    assert 0 < np.mean(r.samples.label == 1) < 0.5 and r.hand is not None
    assert r.dataset.meta["seed"] == 3 and r.plant["mgr_Nm"] == pytest.approx(0.716, abs=1e-3)
    assert list(tmp_path.iterdir()) == []


def test_run_classify_on_a_file(reproduced, tmp_path, monkeypatch):
    out, _ = reproduced
    monkeypatch.chdir(tmp_path)
    r = run_classify(ClassifyConfig(dataset=out / "identify" / "dataset.npz"))
    c = r.head.confusion
    assert c.unperturbed_kept_rate > 0.9 and c.perturbed_caught_rate > 0.9
    assert r.heldout["rmse_augmented_state"] < r.heldout["rmse_nominal_state"]  # claim C3
    assert set(r.fits) == {"nominal", "augmented"} and r.identify is None
    assert list(tmp_path.iterdir()) == []


def test_run_zero_impedance_and_stiffness_without_learned_models(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    z = run_zero_impedance(ZeroImpedanceConfig(feedforward="none,analytic", quick=True))
    assert z.runs["none"].metrics["rms_interaction_torque"] > 0.3
    assert z.runs["analytic"].metrics["rms_interaction_torque"] < 0.2
    assert z.classify is None and z.variants == {}
    s = run_stiffness(StiffnessConfig(feedforward="none,analytic", quick=True))
    assert s.runs["analytic"].metrics["stiffness_slope"] == pytest.approx(3.5, rel=0.05)
    assert s.runs["none"].metrics["stiffness_slope"] > 4.0
    assert list(tmp_path.iterdir()) == []


def test_run_passivity(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_passivity(PassivityConfig(feedforward="none,viscous-overcomp", guard="none", strikes=3, sequences=1))
    assert r.metrics["none"]["passive"] and not r.metrics["viscous-overcomp"]["passive"]
    assert set(r.metrics) == {"none", "viscous-overcomp"} and r.c7 is None
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make, message", [
    (lambda: IdentifyConfig(duration=-1.0), "--duration"),
    (lambda: IdentifyConfig(seed=-5), "--seed"),
    (lambda: ClassifyConfig(features="magic"), "--features"),
    (lambda: ClassifyConfig(seed=-5), "--seed"),
    (lambda: StiffnessConfig(seed=-5), "--seed"),
    (lambda: ZeroImpedanceConfig(speed=5.0), "--speed"),
    (lambda: ZeroImpedanceConfig(feedforward="viscous-overcomp"), "unknown feedforward"),
    (lambda: StiffnessConfig(K_imp=31.0), "series spring stiffness"),
    (lambda: StiffnessConfig(theta_0=1.2), "range of motion"),
    (lambda: PassivityConfig(overcomp=-1.0), "--overcomp"),
    (lambda: PassivityConfig(feedforward="gp", guard="tank"), "position-only"),
    (lambda: PassivityConfig(gp_model=Path("/nonexistent.npz"), feedforward="gp"), "no model file"),
])
def test_configs_refuse_bad_input_when_built(make, message):
    from controllers import ControllerError

    with pytest.raises((UsageError, ControllerError), match=message):
        make()


def _imports(path: Path, package: str) -> set[str]:
    """Modules of the four packages that ``path`` imports anywhere (also inside functions),
    leaving out ``if TYPE_CHECKING:`` blocks."""
    tree = ast.parse(path.read_text())
    me = f"{package}.{path.stem}"
    typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
                   and getattr(block.test, "id", None) == "TYPE_CHECKING" for n in ast.walk(block)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:  # annotations only: no import at run time
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from . import x, from .x import y
                base = package if node.module is None else f"{package}.{node.module}"
                out |= {f"{base}.{a.name}" for a in node.names} if node.module is None else {base}
            elif node.module:
                out.add(node.module)
                out |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in out if m.split(".")[0] in ("testbed", "learning", "controllers", "scenarios") and m != me}


def test_no_import_circle_anywhere():
    modules = {}
    for pkg in ("testbed", "learning", "controllers", "scenarios"):
        for f in (ROOT / pkg).glob("*.py"):
            name = pkg if f.stem == "__init__" else f"{pkg}.{f.stem}"
            modules[name] = f
    graph = {m: {d for d in _imports(f, m.split(".")[0]) if d in modules} for m, f in modules.items()}
    # a package's __init__ importing its own modules is how packages work; every other edge counts
    for m in graph:
        if "." not in m:
            graph[m] = {d for d in graph[m] if not d.startswith(m + ".")}
    state, cycle = {}, []

    def visit(m, stack):
        state[m] = 1
        for d in graph[m]:
            if state.get(d) == 1:
                cycle.append(stack[stack.index(d):] + [d] if d in stack else stack + [d])
            elif d not in state:
                visit(d, stack + [d])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])
    assert not cycle, f"import circle: {' -> '.join(cycle[0])}"
    # the CLI loads scenarios by name (importlib), so no scenario may import it back (the
    # executable's entry, which only starts it, is not a scenario)
    assert not [m for m in graph if "scenarios.cli" in graph[m] and m != "scenarios.entry"]
    # the adapter knows no scenario: it uses the shared infrastructure only (common, and outdir,
    # which itself knows only common and provenance, which knows nothing of ours)
    infra = {"scenarios.common", "scenarios.outdir", "scenarios.provenance"}
    assert not [d for d in graph["scenarios.adapter"] if d.startswith("scenarios.") and d not in infra]
    assert not [d for d in graph["scenarios.outdir"] if d.startswith("scenarios.") and d not in infra]
    assert not [d for d in graph["scenarios.provenance"] if d.startswith("scenarios.")]
    # and the layers: controllers know neither MuJoCo nor the GP class
    for m, f in modules.items():
        if m.startswith("controllers"):
            text = f.read_text()
            assert "import mujoco" not in text and "GaussianProcess" not in text, m


def test_size_limits_refuse_before_running(tmp_path):
    """--duration 1e9 and an 8000-sample dataset are refused with the estimate and the flag
    that allows them (issue 11; the limits are scenarios.estimate's, docs/cli.md)."""
    from learning import Dataset, save_dataset
    from scenarios.classify import ClassifyConfig

    with pytest.raises(UsageError, match="--duration 1e.09 s: estimated about 20000000000 samples.*--allow-large"):
        IdentifyConfig(duration=1e9)
    n = 8000
    t = np.arange(n) * 0.05
    big = Dataset(t=t, theta=np.sin(t), theta_dot=np.cos(t), theta_ddot=-np.sin(t), tau=np.sin(t), meta={})
    save_dataset(tmp_path / "big.npz", big)
    with pytest.raises(UsageError, match="8000 samples.*--allow-large"):
        ClassifyConfig(dataset=tmp_path / "big.npz")
    assert ClassifyConfig(dataset=tmp_path / "big.npz", allow_large=True).allow_large  # the flag lets it through


def test_a_dataset_with_constant_theta_is_refused():
    from learning import Dataset, DatasetError

    t = np.arange(200) * 0.05
    with pytest.raises(DatasetError, match="spans only"):
        Dataset(t=t, theta=np.full(200, 0.3), theta_dot=np.zeros(200), theta_ddot=np.zeros(200),
                tau=np.zeros(200), meta={})
