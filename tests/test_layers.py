"""The packages' layers, one way (docs/design.md section 6):

    testbed    learning          nothing of ours below them
        \\         |
         \\    controllers        may import learning's modules that do not reach the GP class
          \\       |
           scenarios             on top: may import everything

and no import circle anywhere, counting every import: module level, inside functions and
in ``if TYPE_CHECKING:`` blocks (a type-only circle is still a circle a reader must untangle).
The checker is tried on planted trees first, so that a passing verdict on the real tree means
something."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("testbed", "learning", "controllers", "scenarios")
#: what each package may import of ours, besides itself
ALLOWED = {"testbed": set(), "learning": set(), "controllers": {"learning"},
           "scenarios": {"testbed", "learning", "controllers"}}
#: the learning module controllers must never reach, directly or through another module
GP_MODULE = "learning.gp.regressor"


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(root: Path, path: Path) -> set[str]:
    """Modules of the four packages that ``path`` imports anywhere (type-only ones too)."""
    tree = ast.parse(path.read_text())
    me = _module_name(root, path)
    # the package a relative import starts from: the module's own for an __init__
    here = me.split(".") if path.stem == "__init__" else me.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from . import x, from ..x import y
                base = ".".join(here[:len(here) - (node.level - 1)])
                mod = base if node.module is None else f"{base}.{node.module}"
                out.add(mod)
                out |= {f"{mod}.{a.name}" for a in node.names}
            elif node.module:
                out.add(node.module)
                out |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in out if m.split(".")[0] in PACKAGES and m != me}


def import_graph(root: Path) -> dict[str, set[str]]:
    """module -> the modules of ours it imports (names that are attributes, not modules,
    dropped); a package's ``__init__`` importing its own modules is how packages work."""
    files = {}
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            files[_module_name(root, f)] = f
    graph = {m: {d for d in _imports(root, f) if d in files} for m, f in files.items()}
    for m, f in files.items():
        if f.stem == "__init__":
            graph[m] = {d for d in graph[m] if not d.startswith(m + ".")}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every back edge's circle found by a depth-first walk (empty: no circle)."""
    state, found = {}, []

    def visit(m, stack):
        state[m] = 1
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                found.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack + [d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    return found


def reaches(graph: dict[str, set[str]], start: str, target: str) -> bool:
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        if m == target:
            return True
        if m not in seen:
            seen.add(m)
            todo.extend(graph.get(m, ()))
    return False


def layer_violations(root: Path) -> list[str]:
    """One line per broken rule of the module doc."""
    graph = import_graph(root)
    out = [f"import circle: {' -> '.join(c)}" for c in circles(graph)]
    for m, deps in sorted(graph.items()):
        pkg = m.split(".")[0]
        for d in sorted(deps):
            other = d.split(".")[0]
            if other != pkg and other not in ALLOWED[pkg]:
                out.append(f"{m} imports {d}: {pkg} may not import {other}")
            elif pkg == "controllers" and other == "learning" and reaches(graph, d, GP_MODULE):
                out.append(f"{m} imports {d}, which reaches the GP class ({GP_MODULE})")
    return out


def _plant(tmp_path: Path, files: dict[str, str]) -> Path:
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    return tmp_path


CLEAN = {"learning/potential.py": "import numpy\n",
         "learning/gp/__init__.py": "",
         "learning/gp/regressor.py": "from ..potential import x\n",
         "controllers/feedforward.py": "from learning.potential import x\n",
         "scenarios/run.py": "import controllers.feedforward\nfrom learning.gp import regressor\nimport testbed\n"}


def test_a_planted_clean_tree_passes(tmp_path):
    assert layer_violations(_plant(tmp_path, CLEAN)) == []


@pytest.mark.parametrize("name, text, rule", [
    ("learning/potential.py", "def f():\n    from controllers.feedforward import g\n", "learning may not import controllers"),
    ("testbed/rig.py", "import learning.potential\n", "testbed may not import learning"),
    ("controllers/guard.py", "from scenarios.run import main\n", "controllers may not import scenarios"),
    ("controllers/guard.py", "from learning.gp.regressor import GaussianProcess\n", "reaches the GP class"),
    ("controllers/guard.py", "from learning.gp import regressor\n", "reaches the GP class"),
    ("learning/sem/engine.py", "from controllers.feedforward import g\n", "learning may not import controllers"),
    ("controllers/tank/credit.py", "from learning.gp.regressor import GaussianProcess\n", "reaches the GP class"),
])
def test_a_planted_reverse_import_is_caught(tmp_path, name, text, rule):
    files = dict(CLEAN, **{name: text})
    found = layer_violations(_plant(tmp_path, files))
    assert any(rule in line for line in found), found


def test_a_numpy_module_that_imports_the_gp_is_caught_through_it(tmp_path):
    files = dict(CLEAN, **{"learning/potential.py": "from .gp.regressor import GaussianProcess\n",
                           "learning/gp/regressor.py": "import numpy\n"})
    found = layer_violations(_plant(tmp_path, files))
    assert found == ["controllers.feedforward imports learning.potential, which reaches the GP class (learning.gp.regressor)"]


def test_a_planted_type_only_circle_is_caught(tmp_path):
    files = dict(CLEAN, **{"learning/expansions.py": "from typing import TYPE_CHECKING\n"
                                                     "if TYPE_CHECKING:\n    from .gp.regressor import GaussianProcess\n",
                           "learning/gp/regressor.py": "from ..expansions import PositionExpansion\n"})
    found = layer_violations(_plant(tmp_path, files))
    assert found and all("import circle" in line for line in found)
    assert "learning.expansions" in found[0] and "learning.gp.regressor" in found[0]


def test_a_planted_circle_through_a_subpackage_is_caught(tmp_path):
    """Relative imports two levels up resolve: learning/sem/engine.py's ``from ..gp.regressor`` resolves."""
    files = dict(CLEAN, **{"learning/sem/__init__.py": "", "learning/sem/engine.py": "from ..gp.regressor import x\n",
                           "learning/gp/regressor.py": "from ..sem.engine import y\n"})
    found = layer_violations(_plant(tmp_path, files))
    assert found and "learning.sem.engine" in found[0] and "learning.gp.regressor" in found[0], found


def test_the_real_tree_keeps_its_layers():
    assert layer_violations(ROOT) == []


def test_the_real_tree_has_every_package_and_the_gp():
    """Guards the guard: the checker sees the real modules (a wrong root would pass empty)."""
    graph = import_graph(ROOT)
    assert GP_MODULE in graph and "controllers.feedforward" in graph and "learning.potential" in graph
    assert "learning.potential" in graph["controllers.feedforward"]


def test_scenarios_infrastructure_knows_no_experiment():
    graph = import_graph(ROOT)
    # the CLI loads scenarios by name (importlib), so no scenario may import it back (the
    # executable's entry, which only starts it, is not a scenario)
    # the executables (entry, __main__) and the package's lazy attributes only start it
    starters = {"scenarios.cli.entry", "scenarios.cli.__main__", "scenarios.cli"}
    assert not [m for m in graph if "scenarios.cli.sea" in graph[m] and m not in starters]
    # the adapter knows no scenario: it uses the shared infrastructure only (common, and outdir,
    # which itself knows only common and provenance, which knows nothing of ours)
    infra = {"scenarios.cli.common", "scenarios.cli.outdir", "scenarios.cli.provenance"}
    assert not [d for d in graph["scenarios.cli.adapter"] if d.startswith("scenarios.") and d not in infra]
    assert not [d for d in graph["scenarios.cli.outdir"] if d.startswith("scenarios.") and d not in infra]
    assert not [d for d in graph["scenarios.cli.provenance"] if d.startswith("scenarios.")]


def test_controllers_know_neither_mujoco_nor_the_gp_class():
    for f in sorted((ROOT / "controllers").glob("*.py")):
        text = f.read_text()
        assert "import mujoco" not in text and "GaussianProcess" not in text, f.name


def long_functions(root: Path, limit: int = 60) -> list[str]:
    """'module:function (lines)' for every function of the four packages longer than ``limit``."""
    out = []
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    if n > limit:
                        out.append(f"{f.relative_to(root)}:{node.name} ({n} lines)")
    return out


def test_no_function_is_over_60_lines(tmp_path):
    """One concept a function (issue 20): a planted 61-line function is found, the tree has none."""
    body = "def long():\n" + "    x = 1\n" * 60
    files = dict(CLEAN, **{"learning/potential.py": body})
    assert long_functions(_plant(tmp_path, files)) == ["learning/potential.py:long (61 lines)"]
    assert long_functions(ROOT) == []


def long_modules(root: Path, limit: int = 500) -> list[str]:
    """'module (lines)' for every module of the four packages longer than ``limit`` lines."""
    return [f"{f.relative_to(root)} ({n} lines)" for pkg in PACKAGES for f in sorted((root / pkg).rglob("*.py"))
            if (n := len(f.read_text().splitlines())) > limit]


def test_no_module_is_over_500_lines(tmp_path):
    """One concept a file (issue 20): a planted 501-line module is found, the tree has none."""
    files = dict(CLEAN, **{"learning/potential.py": "x = 1\n" * 501})
    assert long_modules(_plant(tmp_path, files)) == ["learning/potential.py (501 lines)"]
    assert long_modules(ROOT) == []


#: what only a scenario's options (scenarios/cli/args/NAME.py) or presenter (scenarios/report/NAME.py) define
NOT_IN_EXPERIMENTS = ("present", "add_arguments", "config_from_args", "RUN")
#: what only presentation imports
PRESENTATION_IMPORTS = ("matplotlib", "rerun", "scenarios.report")


def presentation_in_experiments(root: Path, modules) -> list[str]:
    """'scenarios/MOD.py: NAME' for every option parser, presenter or presentation import an
    experiment module has (issue 20: it holds only its Config, Result and run_MOD)."""
    out = []
    for mod in modules:
        path = root / "scenarios" / f"{mod}.py"
        tree = ast.parse(path.read_text())
        for node in tree.body:
            names = []
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names = [node.name]
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names = [t.id for t in targets if isinstance(t, ast.Name)]
            out += [f"scenarios/{mod}.py: {n}" for n in names if n in NOT_IN_EXPERIMENTS or n.startswith("_fig")]
        out += [f"scenarios/{mod}.py: imports {d}" for d in sorted(_imports_any(root, path))
                if d.startswith(PRESENTATION_IMPORTS)]
    return out


def _imports_any(root: Path, path: Path) -> set[str]:
    """Every module ``path`` imports (ours and others'), relative imports resolved."""
    here = _module_name(root, path).split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(here[:len(here) - (node.level - 1)]) if node.level else ""
            mod = ".".join(p for p in (base, node.module) if p)
            out.add(mod)
    return out


@pytest.mark.parametrize("text, found", [
    ("def present(result, out, progress=None):\n    pass\n", "scenarios/planted.py: present"),
    ("def add_arguments(p):\n    pass\n", "scenarios/planted.py: add_arguments"),
    ("config_from_args = lambda args: None\n", "scenarios/planted.py: config_from_args"),
    ("def _figure(runs):\n    pass\n", "scenarios/planted.py: _figure"),
    ("def run_planted():\n    import matplotlib.pyplot as plt\n", "scenarios/planted.py: imports matplotlib.pyplot"),
    ("from .report.recording import Recording\n", "scenarios/planted.py: imports scenarios.report.recording"),
])
def test_a_planted_experiment_with_presentation_or_options_is_found(tmp_path, text, found):
    files = dict(CLEAN, **{"scenarios/planted.py": '"""An experiment."""\n' + text})
    assert presentation_in_experiments(_plant(tmp_path, files), ["planted"]) == [found]
    clean = dict(CLEAN, **{"scenarios/planted.py": "import numpy\n\n\ndef run_planted(config, progress=None):\n"
                                                   "    return numpy.zeros(3)\n"})
    (tmp_path / "clean").mkdir()
    assert presentation_in_experiments(_plant(tmp_path / "clean", clean), ["planted"]) == []


def test_experiments_hold_only_config_result_and_run():
    """Each scenario's options are scenarios/cli/args/MOD.py, its presenter scenarios/report/MOD.py
    (scenarios.cli.registry), and the experiment module has neither."""
    from scenarios.cli.registry import MODULES

    assert presentation_in_experiments(ROOT, MODULES.values()) == []
    for mod in MODULES.values():
        assert (ROOT / "scenarios" / "cli" / "args" / f"{mod}.py").is_file(), mod
        assert (ROOT / "scenarios" / "report" / f"{mod}.py").is_file(), mod
    graph = import_graph(ROOT)
    # the registry finds them by name (importlib): it imports no scenario itself
    assert not [d for d in graph["scenarios.cli.registry"]
                if d.startswith("scenarios.") and d not in ("scenarios.cli.adapter", "scenarios.cli.common")]


#: the experiment modules: each registered scenario's, and the arm runner of ``--robot arm2``
EXPERIMENTS = ("arm_runs",)


def helpers_in_experiments(root: Path, modules) -> list[str]:
    """'scenarios/MOD.py: NAME' for every public function or class of an experiment module that
    is not its Config, its Result, ``run_MOD`` or ``main`` (issue 20: the rest lives in
    scenarios/protocols/MOD.py, scenarios/report/MOD.py or scenarios/cli/args/MOD.py; a private
    helper of the run may stay)."""
    out = []
    for mod in modules:
        path = root / "scenarios" / f"{mod}.py"
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                ok = node.name in (f"run_{mod}", "main") or node.name.startswith("_")
            elif isinstance(node, ast.ClassDef):
                ok = node.name.endswith(("Config", "Result")) or node.name.startswith("_")
            else:
                continue
            if not ok:
                out.append(f"scenarios/{mod}.py: {node.name}")
    return out


@pytest.mark.parametrize("text, found", [
    ("def simulate_planted(rig, ff):\n    pass\n", "scenarios/planted.py: simulate_planted"),
    ("def verdict(runs):\n    pass\n", "scenarios/planted.py: verdict"),
    ("class CurlFeedforward:\n    pass\n", "scenarios/planted.py: CurlFeedforward"),
])
def test_a_planted_helper_in_an_experiment_is_found(tmp_path, text, found):
    clean = ("from dataclasses import dataclass\n\n\n@dataclass(frozen=True)\nclass PlantedConfig:\n    seed: int = 0\n\n\n"
             "class PlantedResult:\n    pass\n\n\ndef _step(x):\n    return x\n\n\n"
             "def run_planted(config, progress=None):\n    return PlantedResult()\n\n\nmain = None\n")
    files = dict(CLEAN, **{"scenarios/planted.py": clean})
    assert helpers_in_experiments(_plant(tmp_path, files), ["planted"]) == []
    (tmp_path / "scenarios" / "planted.py").write_text(clean + "\n\n" + text)
    assert helpers_in_experiments(tmp_path, ["planted"]) == [found]


def test_experiments_hold_no_public_helpers():
    from scenarios.cli.registry import MODULES

    assert helpers_in_experiments(ROOT, (*MODULES.values(), *EXPERIMENTS)) == []
    flat = sorted(p.stem for p in (ROOT / "scenarios").glob("*.py") if p.stem != "__init__")
    assert flat == sorted((*MODULES.values(), *EXPERIMENTS)), "a module beside the experiments belongs in a subpackage"


# Issue 20: scenarios/cli/ is the one place that defers imports for fast answers.  Outside it a
# function-local import is an optional extra's, or in one of these light modules that `sea` imports
# to check its input, each for the reason given (docs/cli.md section 5).  The one list of them.
OPTIONAL_EXTRAS = {"ray", "mcap_ros2"}
DEFERRING = {
    "learning/model_io.py": "numpy and the GP once the file is known to be a model (sea export refuses without numpy)",
    "learning/mode_index.py": "numpy and the dataset checks once the index's JSON is read",
    "testbed/payloads.py": "MuJoCo: check_masses answers --payloads while the options are parsed",
    "testbed/logs.py": "scipy's filters once a log's rows are checked (sea import)",
    "scenarios/protocols/impedance.py": "numpy and classify: stiffness builds its Config here before numpy",
    "scenarios/protocols/stiffness.py": "numpy: --b-imp -5 is refused before numpy",
    "scenarios/identify.py": "the ODE plant (scipy) only for --plant ode",
}


def local_imports(root: Path) -> list[tuple[str, int, str]]:
    """(file, line, module) of every import inside a function of the four packages, cli/ excluded."""
    found = []
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            rel = f.relative_to(root).as_posix()
            if rel.startswith("scenarios/cli/"):
                continue
            for fn in ast.walk(ast.parse(f.read_text())):
                if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                    for node in ast.walk(fn):
                        if isinstance(node, ast.Import):
                            found += [(rel, node.lineno, a.name) for a in node.names]
                        elif isinstance(node, ast.ImportFrom):
                            found.append((rel, node.lineno, "." * node.level + (node.module or "")))
    return sorted(set(found))


def stray_local_imports(root: Path) -> list[tuple[str, int, str]]:
    return [(f, line, m) for f, line, m in local_imports(root)
            if f not in DEFERRING and m.split(".")[0] not in OPTIONAL_EXTRAS]


def test_a_planted_deferred_import_outside_the_cli_is_found(tmp_path):
    for pkg in PACKAGES:
        (tmp_path / pkg / "cli").mkdir(parents=True)
    (tmp_path / "scenarios" / "cli" / "entry.py").write_text("def main():\n    import numpy\n")
    (tmp_path / "scenarios" / "protocols").mkdir()
    (tmp_path / "scenarios" / "protocols" / "stiffness.py").write_text("def run():\n    import numpy as np\n")
    (tmp_path / "scenarios" / "passivity.py").write_text(
        "import controllers\n\ndef run():\n    from controllers import EnergyTank\n")
    (tmp_path / "learning" / "ray_pool.py").write_text("def pool():\n    import ray\n    return ray\n")
    assert stray_local_imports(tmp_path) == [("scenarios/passivity.py", 4, "controllers")]


def test_imports_are_deferred_only_in_the_cli_and_the_listed_modules():
    assert stray_local_imports(ROOT) == []
    used = {f for f, _, m in local_imports(ROOT) if m.split(".")[0] not in OPTIONAL_EXTRAS}
    assert used == set(DEFERRING), f"listed but deferring nothing: {sorted(set(DEFERRING) - used)}"
