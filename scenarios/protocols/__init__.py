"""How the experiments are run, apart from their ``Config``, ``Result`` and ``run_NAME``
(which stay at ``scenarios/NAME.py``): what the three impedance experiments share, the
feedforward choice, the learned models and the controller (``impedance``); the passivity
experiment's simulations, checks and verdict (``passivity``) and its closed probe cycles
(``probe_cycles``); the single runs of zero impedance (``zero_impedance``) and of the
stiffness (``stiffness``); the classify experiment's paper figures, baselines and held-out
run (``classify``); the payload-switch run's parts (``payload_switch``); the classifier's
rate rules (``rates``); the plant families and their boxes (``families``), the ODE
plant's adapter (``ode_plant``); where every default was tuned (``tuning``); and the
two-joint arm's identification and separation (``arm_identify``), tip rendering
(``arm_rendering``) and passivity (``arm_passivity``).

A new experiment's numerics beyond its run go here, as ``protocols/NAME.py``; its files
and figures go to ``scenarios/report/NAME.py``, its options to ``scenarios/cli/args/``.
Nothing is imported here."""
