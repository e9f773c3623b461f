"""Which modules make up each scenario, found by name without importing any before it is needed.

A scenario ``NAME`` (module name ``MOD``) is three modules:

* ``scenarios.MOD``: its Config, Result and ``run_MOD(config, progress) -> result``
  (numerics, no files);
* ``scenarios.cli.args.MOD``: ``DESCRIPTION``, ``add_arguments(parser)`` and
  ``config_from_args(args) -> config`` (light: ``--help`` and bad input answer fast);
* ``scenarios.report.MOD``: ``present(result, out, progress) -> summary`` (files,
  figures, the recording).

:class:`Scenario` puts them together as what :mod:`scenarios.cli.adapter` runs, each
module imported on first use (``importlib``): the only place besides the command line
that defers imports for fast answers.

``--robot arm2`` (scenarios/cli/args/robot.py): a config whose ``robot`` is "arm2" (a
``scenarios.arm_runs.ArmRunConfig``) is run by ``scenarios.arm_runs`` and presented by
``scenarios.report.arm_runs``, whichever 1-DOF scenario's command built it.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

from .adapter import run_scenario
from .common import UsageError

__all__ = ["SCENARIOS", "Scenario", "scenario", "scenario_main"]

#: Scenario name -> module name under scenarios/ (each is also ``python -m scenarios.MOD``).
MODULES = {
    "identify": "identify",
    "classify": "classify",
    "modes": "modes",
    "zero-impedance": "zero_impedance",
    "stiffness": "stiffness",
    "passivity": "passivity",
    "payload-switch": "payload_switch",
    "arm": "arm",
}


@dataclass(frozen=True)
class Scenario:
    """One scenario's modules, imported when first asked for."""

    NAME: str
    module: str

    def _part(self, package: str, module: str | None = None) -> ModuleType:
        return importlib.import_module(f"{package}.{module or self.module}")

    #: scenarios.MOD, scenarios.cli.args.MOD, scenarios.report.MOD
    experiment = property(lambda self: self._part("scenarios"))
    arguments = property(lambda self: self._part("scenarios.cli.args"))
    report = property(lambda self: self._part("scenarios.report"))

    @property
    def description(self) -> str:
        return self.arguments.DESCRIPTION

    def add_arguments(self, parser) -> None:
        self.arguments.add_arguments(parser)

    def config_from_args(self, args):
        return self.arguments.config_from_args(args)

    def _target(self, config) -> str:
        """The experiment module a config belongs to: its class's ``EXPERIMENT`` when another
        experiment runs under this command's name (``classify --modes``: modes; ``--robot
        arm2``: arm_runs), else this scenario's."""
        return getattr(type(config), "EXPERIMENT", self.module)

    def RUN(self, config, progress=None):
        module = self._target(config)
        return getattr(self._part("scenarios", module), f"run_{module}")(config, progress)

    def present(self, result, out, progress=None) -> dict:
        return self._part("scenarios.report", self._target(result.config)).present(result, out, progress)


SCENARIOS = {name: Scenario(name, module) for name, module in MODULES.items()}


def scenario(name: str) -> Scenario:
    """The scenario called ``name`` (``sea run NAME``); an unknown name is a usage error."""
    if name not in SCENARIOS:
        raise UsageError(f"unknown scenario {name!r}; choose one of: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def scenario_main(name: str):
    """The ``main(argv)`` of ``python -m scenarios.MOD``: ``sea run NAME``."""
    def main(argv: list[str] | None = None) -> int:
        return run_scenario(scenario(name), argv)

    return main
