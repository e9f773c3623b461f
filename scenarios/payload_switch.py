"""``sea run payload-switch``: zero impedance while the payload changes (issue 8).

The probe drives the load over +-1.2 rad at +-0.5 rad/s (as ``zero-impedance``)
while a payload (0, 0.3, 0.6 kg at 0.10 m) is changed at seeded times.  Compared:
``switching`` (the per-mode learned GP feedforwards, the one in use chosen online by
``controllers.ModeEstimator`` from the spring torque and the pad's force sensor,
with the modes' rigid-body fits as its models),
``oracle`` (the same feedforwards, told the true mode), ``pooled`` (one GP on the
same identification data, modes pooled), ``analytic`` (the nominal mass, as in the
other experiments) and ``none``.  The learned models come from ``identify
--payloads`` + ``classify --modes 3`` run in memory, or from a ``modes.json`` index.

``switching+tank`` is ``switching`` behind the energy tank (its load values following
the estimated payload), ``oracle+tank`` the oracle behind a tank that knows the
mounted payload; a guarded run's verdict counts the tank's level in the storage (S + T).

Reported: RMS interaction torque per feedforward; the estimator's detection latency
after each switch (ms) and its false switches per minute; and the passivity of the
judged runs by the interval dissipation inequality of ``controllers.passivity``
over the whole run, by a stated storage rule: S = 1/2 J_k theta_dot^2 + m_k g r (1 -
cos theta) + U_k(theta) with k the payload mounted, i.e. a payload's compensation
potential travels with the payload.  A mount is a port of its own: the jump of S at
the link's state when the payload is welded on or taken off (the hand's work) is
booked as port input and reported.  A controller still running another payload's
model (detection latency) applies p_in_use - p_k, which S does not store: its work
shows as injection.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import controllers  # lazy packages: scipy, the GPs and MuJoCo are imported when first used
import learning
import testbed
from testbed.payloads import PayloadError, check_masses  # numpy only: the masses are checked while parsing

from .cli.common import Progress, UsageError, check_seed
from .cli.registry import scenario_main
from .modes import DEFAULT_PAYLOADS
from .protocols.zero_impedance import RANGE, SPEED  # the probe as zero-impedance's
from .protocols.payload_switch import (detection_metrics, learn_modes, payload_schedule, simulate_payload_switch,
                                       switch_feedforward, switch_passivity)

NAME = "payload-switch"
__all__ = ["NAME", "PayloadSwitchConfig", "PayloadSwitchResult", "run_payload_switch", "main", "MASSES", "SPEED",
           "RANGE"]

MASSES = DEFAULT_PAYLOADS  # kg at 0.10 m: the modes experiment's
CYCLES, QUICK_CYCLES = 6, 3  # back-and-forth sweeps: 58 s and 29 s
FEEDFORWARDS = ("switching", "switching+tank", "oracle", "oracle+tank", "pooled", "analytic", "none")
#: The runs whose passivity is judged (the others have no mode-dependent potential).
JUDGED = ("switching", "switching+tank", "oracle", "oracle+tank")


@dataclass(frozen=True)
class PayloadSwitchConfig:
    """seed; quick (3 sweeps, else 6); modes_index : a ``modes.json`` of ``classify
    --modes`` (None: learn in memory); model : MJCF file (None: default)."""

    seed: int = 0
    quick: bool = False
    modes_index: Path | None = None
    model: Path | None = None
    masses: tuple = MASSES
    #: the feedforwards to run (the judged ones always; the others for the comparison)
    feedforwards: tuple = FEEDFORWARDS

    def __post_init__(self):
        check_seed(self.seed)
        if not set(JUDGED) <= set(self.feedforwards) <= set(FEEDFORWARDS):
            raise UsageError(f"payload-switch feedforwards must include {', '.join(JUDGED)} and be among "
                             f"{', '.join(FEEDFORWARDS)}, got {self.feedforwards}")
        try:
            masses = check_masses(self.masses)
        except PayloadError as e:
            raise UsageError(str(e)) from None
        if masses[0] != 0.0 or list(masses) != sorted(masses):
            raise UsageError(f"payload-switch masses must start at 0 kg and ascend, got {list(masses)}")
        object.__setattr__(self, "masses", masses)
        if self.modes_index is not None:
            models = learning.load_mode_index(self.modes_index)  # ModelError (exit 2) before anything runs
            if models.feature_set != "augmented" or len(models.gps) != len(masses) or models.coefficients is None:
                raise UsageError(f"--modes-index {self.modes_index}: needs {len(masses)} modes on the augmented "
                                 f"state with their rigid-body coefficients (classify --modes 3), got "
                                 f"{len(models.gps)} on {models.feature_set!r}")

    @property
    def cycles(self) -> int:
        return QUICK_CYCLES if self.quick else CYCLES


@dataclass(frozen=True)
class PayloadSwitchResult:
    """Per feedforward: trajectory, metric mask and RMS interaction torque (N m); the
    switching run's estimator history and metrics; the schedule; the learning."""

    config: PayloadSwitchConfig
    runs: dict = field(repr=False)
    rms: dict
    schedule: object
    history: object = field(repr=False)
    detection: dict
    passivity: dict
    learning: dict


def run_payload_switch(config: PayloadSwitchConfig, progress: Progress | None = None) -> PayloadSwitchResult:
    """Learn (or load) the modes, then render zero impedance with every feedforward."""
    rig = testbed.Rig(config.model)
    per_mode, coefficients, pooled, learning_info = learn_modes(config, progress)
    probe = testbed.ProbeDrive.sweep((-RANGE,) + (RANGE, -RANGE) * config.cycles, SPEED, rig.dt)
    schedule = payload_schedule(config, len(probe.theta) * rig.dt)
    runs, rms, histories, in_use, ffs = {}, {}, {}, {}, {}
    for name in config.feedforwards:
        ff, est = switch_feedforward(name, per_mode, coefficients, pooled, rig)
        traj = simulate_payload_switch(rig, ff, schedule, probe, config.seed, -RANGE)
        mask = probe.cruise[: len(traj)].copy()
        runs[name], rms[name], ffs[name] = (traj, mask), controllers.rms_over(traj.tau_ext, mask), ff
        if est is not None:
            histories[name] = est.history()
            inner = getattr(ff, "feedforward", ff)  # the switching feedforward inside a tank
            in_use[name] = inner.modes_in_use()[: len(traj)]
        elif name in ("oracle", "oracle+tank"):
            in_use[name] = traj.mode
        if progress is not None:
            progress.note(f"payload-switch {name:>14}: RMS interaction torque {rms[name]:.4f} N m")
    detection = detection_metrics(histories["switching"], schedule, runs["switching"][0])
    potentials = [f.potential for f in ffs["oracle"].feedforwards]
    # a guarded run's storage includes its tank (S + T, docs/passivity.md)
    tanks = {n: np.asarray(ffs[n].history().tank) for n in JUDGED if hasattr(ffs[n], "history")}
    passivity = {n: switch_passivity(runs[n][0], in_use[n], potentials, rig, tanks.get(n)) for n in JUDGED}
    jumps = ffs["switching"].storage_jumps()
    passivity["switching"].update(controller_storage_jumps_J=float(jumps.total), controller_switches=int(len(jumps.jump)),
                                  largest_storage_jump_J=float(np.max(np.abs(jumps.jump))) if len(jumps.jump) else 0.0)
    return PayloadSwitchResult(config, runs, rms, schedule, histories["switching"], detection, passivity, learning_info)


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
