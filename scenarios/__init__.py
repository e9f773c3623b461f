"""The experiments and everything around them, one room each (docs/design.md section 6):

* ``scenarios/NAME.py``: one experiment each (``python -m scenarios.NAME``, ``sea run NAME``):
  its Config, its Result and ``run_NAME``, which computes and writes nothing; ``arm_runs`` runs
  the same experiments on the two-joint arm (``--robot arm2``);
* ``protocols/``: the rest of each experiment's numerics (its single simulations, schedules,
  checks, verdicts) and what several share (the impedance set-up, the probe cycles, the
  rates, the plant families, the tuning seeds);
* ``report/``: what a run shows (files, figures, the Rerun recording, summary.json, REPORT.md);
* ``cli/``: the ``sea`` command, options, out dirs, estimates, import and export;
* ``sweep/``: robustness sweeps over seeds and plants.
"""
