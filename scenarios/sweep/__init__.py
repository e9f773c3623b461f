"""Robustness sweeps (``sea sweep``): the spec (``spec``), the config fields a sweep may turn
(``knobs``) and the task's own options (``options``), its tasks (``tasks``), the engines
that run them (``engines``: serial, a process pool, Ray), the journal (``journal``), the
aggregates (``aggregate``), the detection methods a task runs (``detection``) and the
working folder (``workdir``); the command is ``scenarios.cli.sweep``, the figures
``scenarios.report.sweep``.  Nothing is imported here, so that ``sea sweep --help`` stays fast."""
