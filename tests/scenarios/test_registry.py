"""The registry runs each config in the experiment it belongs to: a scenario's own, or the one
its class names (``EXPERIMENT``) when another experiment runs under the command's name."""
from scenarios.arm_runs import ArmRunConfig
from scenarios.classify import ClassifyConfig
from scenarios.cli.registry import SCENARIOS
from scenarios.modes import ModesConfig


def test_each_config_goes_to_its_own_experiment():
    classify = SCENARIOS["classify"]
    assert classify._target(ClassifyConfig()) == "classify"
    assert classify._target(ModesConfig()) == "modes"  # sea run classify --modes
    assert SCENARIOS["stiffness"]._target(ArmRunConfig("stiffness")) == "arm_runs"  # --robot arm2
    assert SCENARIOS["modes"]._target(ModesConfig()) == "modes"


def test_a_planted_config_of_another_experiment_is_run_and_presented_there(monkeypatch):
    import importlib

    calls = []

    class Planted:
        EXPERIMENT = "planted"

    class Result:
        config = Planted()

    real = importlib.import_module

    def fake(name):
        if name == "scenarios.planted":
            return type("M", (), {"run_planted": staticmethod(lambda c, p: calls.append(("run", c)) or Result())})
        if name == "scenarios.report.planted":
            return type("R", (), {"present": staticmethod(lambda r, o, p: calls.append(("present", o)) or {})})
        return real(name)

    monkeypatch.setattr(importlib, "import_module", fake)
    s = SCENARIOS["identify"]
    result = s.RUN(Planted())
    s.present(result, "OUT")
    assert [c[0] for c in calls] == ["run", "present"] and calls[1][1] == "OUT"
