"""The command line (docs/cli.md): the ``sea`` command (``sea``), the executable and its
signal contract (``entry``, ``signals``), how a scenario runs from it (``adapter``: one
line and an exit status for every failure), output directories that appear whole or not
at all (``outdir``, ``provenance``), the size estimates that refuse a run too large
(``estimate``), the argument and file helpers every scenario shares (``common``), each
scenario's options (``args``), the table that finds a scenario's modules by name
(``registry``), the Rerun viewer (``viewer``), and the commands that are no experiment:
``sea sweep`` (``sweep``), ``sea import`` of a real rig's log (``import_log``) and ``sea
export`` of a learned feedforward (``export``).

This is the layer that answers fast: ``sea --help`` and every refusal of bad input are
decided before MuJoCo, scipy or the controllers are imported (tests/scenarios/
test_fast_answers.py), so nothing is imported here; ``main`` and ``SCENARIOS`` are
loaded on first use (PEP 562), and ``python -m scenarios.cli`` installs the signal
contract before anything else (``__main__``).
"""
from importlib import import_module

__all__ = ["main", "SCENARIOS", "run_scenario", "scenario_main"]


def __getattr__(name: str):
    if name in __all__:
        return getattr(import_module(".sea", __name__), name)
    raise AttributeError(f"module 'scenarios.cli' has no attribute {name!r}")
