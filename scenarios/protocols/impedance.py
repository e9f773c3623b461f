"""What the three impedance experiments share: feedforward choice, learned models,
the controller, and the storage function of a run (their options:
scenarios.cli.args.impedance; their files: scenarios.report.rendering).

The learned models come from ``classify`` (``model.npz`` on the nominal state for
``gp``, ``model_sgn.npz`` on the augmented state for ``gp-sgn``): given with
``--gp-model`` / ``--gp-sgn-model``, or made by running ``classify`` first into
``OUT/classify``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import controllers  # lazy packages: scipy, MuJoCo and the GP are imported when first used
import learning
import testbed

from ..cli import estimate
from ..cli.common import UsageError, check_seed

if TYPE_CHECKING:
    import numpy as np
    from controllers import EnergyTank, ImpedanceController
    from testbed import Rig, Trajectory

# The deferred imports: numpy, and classify (numpy) in learned_models: stiffness builds its
# Config on this module to refuse bad input before numpy
# (docs/cli.md, "Fast answers").

__all__ = ["RENDER_FEEDFORWARDS", "PASSIVITY_FEEDFORWARDS", "DESIGN_MGR",
           "VISCOUS_BETA_HAT", "COULOMB_C", "DESIGN_INERTIA", "TANK_CAPACITY", "TANK_EFFICIENCY", "TANK_SENSOR_BOUND",
           "feedforward_names", "guard_names", "MODEL_FILES",
           "configurations", "check_guards", "RESIDUAL_FEEDFORWARDS", "learned_models", "make_feedforward_for", "with_tank", "controller_potential",
           "physical_energy", "overcomp_value", "note_guard", "ExperimentConfig",
           "RenderRun", "RenderResult", "render_all", "ProbeCyclesConfig"]

#: The impedance of the paper's Fig. 9 stiffness and of the passivity test: N m/rad, N m s/rad
#: (K_imp = 3.5 with B_imp = 0 is linearly unstable, docs/design.md section 2).
K_IMP, B_IMP = 3.5, 0.1
RENDER_FEEDFORWARDS = ("none", "analytic", "gp", "gp-sgn")
PASSIVITY_FEEDFORWARDS = RENDER_FEEDFORWARDS + ("viscous-overcomp", "coulomb-overcomp")
#: Feedforwards with a velocity-dependent residual (``has_residual``): what a guard wraps.
RESIDUAL_FEEDFORWARDS = ("gp-sgn", "viscous-overcomp", "coulomb-overcomp")
#: m g r from the design values (0.73 kg, 0.10 m), what a lab would compute by hand.
DESIGN_MGR = 0.73 * 9.81 * 0.10
#: Load inertia about the axis from the design values (models/actuator.xml), kg m^2.
DESIGN_INERTIA = 7.8e-3
#: Over-compensated Coulomb friction, N m: above the load's true dry friction near
#: theta = 0 (0.05 N m, 0.065 N m static), so the loop self-oscillates.
COULOMB_C = 0.2
#: Energy tank (controllers.guard): capacity (and initial budget), J, and the share
#: of the measured load-side dissipation it credits.  0.05 J keeps gp-sgn's
#: transparency (stiffness line error 0.041 against 0.045 N m at 0.02 J) and lets a
#: ring-down settle within 3 s (docs/passivity.md).
TANK_CAPACITY = 0.05
TANK_EFFICIENCY = 0.9
#: The contact-site sensor's error bound the scenarios' tank credits under (gain, bias N m):
#: the simulated sensor is exact (testbed: the contact force itself), so none.  A real
#: rig states its own; EnergyTank's default is 10 % and 0.02 N m, and docs/passivity.md
#: ("Sensor errors") gives what that bound costs in transparency.
TANK_SENSOR_BOUND = (0.0, 0.0)
#: Over-compensated viscous friction, N m s/rad: far above the true 0.01 + B_imp, so
#: clearly active (docs/design.md section 2: use 0.3-0.5).
VISCOUS_BETA_HAT = 0.4
#: controllers.GUARD_NAMES and controllers.FEEDFORWARD_NAMES, repeated so that checking
#: --guard and --feedforward does not import the controllers (scipy); a test keeps them equal.
GUARD_NAMES = ("none", "tank")
FEEDFORWARD_NAMES = ("none", "analytic", "gp", "gp-sgn", "viscous-overcomp", "coulomb-overcomp")
MODEL_FILES = {"gp": "model.npz", "gp-sgn": "model_sgn.npz"}
MODEL_FEATURES = {"gp": 3, "gp-sgn": 4}
#: classify's feature set behind each learned feedforward.
MODEL_SETS = {"gp": "nominal", "gp-sgn": "augmented"}


#: What no --guard means: both, wherever a guard applies.
DEFAULT_GUARDS = ("none", "tank")


def guard_names(arg: str | None) -> tuple[str, ...]:
    """Parse --guard (None: ``DEFAULT_GUARDS``); an unknown guard is a usage error listing the valid ones."""
    if arg is None:
        return DEFAULT_GUARDS
    names = tuple(n.strip() for n in str(arg).split(",") if n.strip())
    bad = [n for n in names if n not in GUARD_NAMES]
    if bad or not names:
        raise UsageError(f"unknown guard {', '.join(map(repr, bad)) or repr(arg)}; choose from: "
                         f"{', '.join(GUARD_NAMES)} (or a comma-separated list)")
    return names


def overcomp_value(arg) -> float | None:
    """Parse --overcomp (N m for coulomb-overcomp, N m s/rad for viscous-overcomp)."""
    if arg is None:
        return None
    v = float(arg)
    if not (math.isfinite(v) and v >= 0.0):
        raise UsageError(f"--overcomp must be a finite number >= 0 (c in N m for coulomb-overcomp, beta_hat in "
                         f"N m s/rad for viscous-overcomp), got {arg}")
    return v


def check_guards(names: tuple[str, ...], arg: str | None) -> None:
    """A guard wraps only feedforwards with a residual; asking for one (``--guard``
    given) when none of the chosen feedforwards has one is a usage error, raised
    before anything runs."""
    if arg is not None and "tank" in guard_names(arg) and not any(n in RESIDUAL_FEEDFORWARDS for n in names):
        raise UsageError(f"--guard tank: {', '.join(names)} {'is' if len(names) == 1 else 'are'} position-only "
                         "(a potential and nothing for a tank to guard); guard one of "
                         f"{', '.join(RESIDUAL_FEEDFORWARDS)}, or use --guard none")


def configurations(names: tuple[str, ...], guards: tuple[str, ...], models: dict, rig: Rig,
                   overcomp: float | None = None) -> dict:
    """Label -> factory of a fresh feedforward, for every name and guard asked for.

    Position-only feedforwards run unguarded whatever ``guards`` says; the others
    once per guard (``NAME`` and ``NAME+tank``).  Factories, because a guard has
    state: every run gets a new one.
    """
    out = {}
    for n in names:
        if "none" in guards or n not in RESIDUAL_FEEDFORWARDS:
            out[n] = lambda n=n: make_feedforward_for(n, models, overcomp=overcomp)
        if "tank" in guards and n in RESIDUAL_FEEDFORWARDS:
            out[f"{n}+tank"] = lambda n=n: with_tank(make_feedforward_for(n, models, overcomp=overcomp), rig)
    return out


def note_guard(name: str, ff, t: np.ndarray, metrics: dict, logs: dict) -> None:
    """For a guarded run: its tank history into ``logs`` (for the recording) and, in
    ``metrics[name]``, how much of the residual it let through and the unguarded run's
    figures beside them (``unguarded``)."""
    if not hasattr(ff, "history"):
        return
    h = ff.history()
    logs[name] = (t, h)
    metrics[name]["guard"] = dict(kind="tank", min_tank_J=float(h.tank.min()), mean_scale=float(h.scale.mean()))
    plain = name.split("+")[0]
    if plain in metrics:
        metrics[name]["unguarded"] = {k: v for k, v in metrics[plain].items() if k.startswith(("rms", "stiff"))}


def with_tank(ff, rig: Rig) -> EnergyTank:
    """The energy-tank guard around ``ff`` with the load's design values."""
    return controllers.EnergyTank(ff, dt=rig.dt, load_inertia=DESIGN_INERTIA, mgr=DESIGN_MGR, capacity=TANK_CAPACITY,
                                  efficiency=TANK_EFFICIENCY, gain_error=TANK_SENSOR_BOUND[0],
                                  bias=TANK_SENSOR_BOUND[1])


def feedforward_names(arg: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    """Parse --feedforward; unknown names are a usage error listing the valid ones."""
    if arg == "all":
        return allowed
    names = tuple(n.strip() for n in arg.split(",") if n.strip())
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        known = f" (known to controllers: {', '.join(FEEDFORWARD_NAMES)})" if bad and bad[0] in FEEDFORWARD_NAMES else ""
        raise UsageError(f"unknown feedforward {', '.join(map(repr, bad)) or repr(arg)} for this experiment; "
                         f"choose from: {', '.join(allowed)}, or all{known}")
    return names


@dataclass(frozen=True)
class ExperimentConfig:
    """What the three impedance experiments share (SI units).

    feedforward : names, comma-separated, or "all" (the experiment's list); guard :
    ``--guard`` as given (None: both, where a guard applies); gp_model, gp_sgn_model :
    classify's model files (None: run classify first); seed, quick, model (MJCF).
    """

    feedforward: str = "all"
    guard: str | None = None
    gp_model: Path | None = None
    gp_sgn_model: Path | None = None
    seed: int = 0
    quick: bool = False
    model: Path | None = None
    allow_large: bool = False

    #: The feedforwards this experiment offers (set by each subclass).
    ALLOWED = RENDER_FEEDFORWARDS

    def __post_init__(self):
        check_seed(self.seed)
        check_guards(self.names, self.guard)  # also refuses unknown names and guards
        for flag, path in (("--gp-model", self.gp_model), ("--gp-sgn-model", self.gp_sgn_model)):
            if path is not None and not Path(path).is_file():
                raise UsageError(f"{flag}: no model file at {str(path)!r}")

    @property
    def names(self) -> tuple[str, ...]:
        return feedforward_names(self.feedforward, self.ALLOWED)

    @property
    def n_runs(self) -> int:
        """Runs per protocol step: one per feedforward, guarded ones once per guard, and the
        paper's literal gp (theta_dot = 0) beside gp."""
        return (sum(len(self.guards) if n in RESIDUAL_FEEDFORWARDS else 1 for n in self.names)
                + ("gp" in self.names))

    def simulated_seconds(self) -> float:
        """s of simulation the whole experiment runs (each subclass: its protocol)."""
        raise NotImplementedError

    def check_size(self) -> None:
        """Refuse a run past the size limits (scenarios.cli.estimate) unless --allow-large;
        called last by each subclass's ``__post_init__``, once its own values are checked."""
        given = {"gp": self.gp_model, "gp-sgn": self.gp_sgn_model}
        first = any(n in given and given[n] is None for n in self.names)
        estimate.check(estimate.experiment_estimate(f"{self.n_runs} runs, {self.simulated_seconds():,.0f} s "
                                                    "simulated", self.simulated_seconds(), first), self.allow_large)

    @property
    def guards(self) -> tuple[str, ...]:
        return guard_names(self.guard)


@dataclass(frozen=True)
class ProbeCyclesConfig(ExperimentConfig):
    """A rendering experiment whose probe goes back and forth ``cycles`` times
    (None: CYCLES, --quick QUICK_CYCLES)."""

    cycles: int | None = None

    CYCLES, QUICK_CYCLES = 2, 1

    def __post_init__(self):
        super().__post_init__()
        if self.n_cycles < 1:
            raise UsageError(f"--cycles must be at least 1, got {self.cycles}")

    @property
    def n_cycles(self) -> int:
        return self.cycles if self.cycles is not None else (self.QUICK_CYCLES if self.quick else self.CYCLES)


def learned_models(config: ExperimentConfig, progress=None):
    """The GP models the chosen feedforwards need: (models, classify result or None).

    ``models`` maps "gp" / "gp-sgn" to (GaussianProcess, model file or None); a model
    not given as a file is fitted by running classify in memory (path None; its files
    are written by :func:`write_models`).  No files are written here.
    """
    need = [n for n in config.names if n in MODEL_FILES]
    given = {"gp": config.gp_model, "gp-sgn": config.gp_sgn_model}
    made = None
    if any(given[n] is None for n in need):
        from ..classify import ClassifyConfig, run_classify

        if progress is not None:
            progress.note("no learned model given: running classify first")
        made = run_classify(ClassifyConfig(seed=config.seed, model=config.model), progress)
    models = {}
    for n in need:
        if given[n] is None:
            models[n] = (made.fits[MODEL_SETS[n]].gp, None)  # None: made here, written by write_models
            continue
        gp = learning.load_model(given[n])
        if gp.n_features_in_ != MODEL_FEATURES[n]:
            raise UsageError(
                f"model file {str(given[n])!r} has {gp.n_features_in_} features {gp.feature_names_}, but the "
                f"'{n}' feedforward needs {MODEL_FEATURES[n]} "
                f"({'theta, theta_dot, theta_ddot, sgn(theta_dot)' if n == 'gp-sgn' else 'theta, theta_dot, theta_ddot'}); "
                f"pass classify's {MODEL_FILES[n]}")
        models[n] = (gp, Path(given[n]))
    return models, made


@dataclass(frozen=True)
class RenderRun:
    """One rendering run: its trajectory, the samples its metric used, its metrics."""

    traj: Trajectory = field(repr=False)
    used: np.ndarray = field(repr=False)
    metrics: dict


@dataclass(frozen=True)
class RenderResult:
    """A rendering experiment: one run per feedforward label (``NAME``, ``NAME+tank``),
    the paper's literal ``gp`` variant, the guards' histories, the models used."""

    config: ExperimentConfig
    runs: dict[str, RenderRun] = field(repr=False)
    variants: dict
    guard_logs: dict = field(repr=False)
    models: dict = field(repr=False)
    classify: object = field(repr=False)


def render_all(config: ExperimentConfig, one_run, variant_keys: tuple[str, ...], progress=None,
               describe=None) -> RenderResult:
    """The rendering skeleton: every feedforward (and guard) through ``one_run(rig, ff)
    -> (trajectory, used mask, metrics)``, then the paper's literal ``gp`` at theta_dot
    = 0 as a variant (its ``variant_keys``)."""
    rig = testbed.Rig(config.model)
    models, made = learned_models(config, progress)
    runs, metrics, logs = {}, {}, {}
    for name, make in configurations(config.names, config.guards, models, rig).items():
        ff = make()
        traj, used, metrics[name] = one_run(rig, ff)
        note_guard(name, ff, traj.t, metrics, logs)
        runs[name] = RenderRun(traj, used, metrics[name])
        if progress is not None and describe is not None:
            progress.note(describe(name, metrics[name]))
    variants = {}
    if "gp" in config.names:  # the paper's literal evaluation at theta_dot = 0, for comparison
        _, _, m = one_run(rig, make_feedforward_for("gp", models, branch_evaluation=False))
        variants["gp-zero-velocity"] = {k: m[k] for k in variant_keys}
    return RenderResult(config, runs, variants, logs, models, made)


def make_feedforward_for(name: str, models: dict, *, branch_evaluation: bool = True, overcomp: float | None = None):
    """The feedforward object for a name (the learned ones wrap the GP's fast path).

    ``overcomp``: c (N m) of ``coulomb-overcomp`` or beta_hat (N m s/rad) of
    ``viscous-overcomp`` instead of the defaults ``COULOMB_C``, ``VISCOUS_BETA_HAT``.

    ``branch_evaluation``: evaluate the GP on the data's motion branches at their
    median speed (``controllers.GPFeedforward``, ``branch_speed``) instead of the
    paper's literal theta_dot = 0, which lies between the branches with no data.
    """
    if name == "none":
        return controllers.NoFeedforward()
    if name == "analytic":
        return controllers.AnalyticGravity(DESIGN_MGR)  # ANALYTIC_MASS_ERROR, 10 % on the mass
    if name == "viscous-overcomp":
        return controllers.ViscousOvercompensation(VISCOUS_BETA_HAT if overcomp is None else overcomp)
    if name == "coulomb-overcomp":
        return controllers.CoulombOvercompensation(DESIGN_MGR, COULOMB_C if overcomp is None else overcomp)
    gp = models[name][0]
    v = gp.branch_speed() if branch_evaluation else 0.0
    # the position part: the branch average, or theta_dot = 0 (and sgn = 0) when literal
    expansion = gp.branch_average_expansion(v) if v > 0 else gp.position_expansion()
    exact = controllers.GPFeedforward(gp.predict_one, gp.n_features_in_, expansion=expansion, use_sgn=name == "gp-sgn",
                              branch_speed=v)
    # 1 kHz fast path: a spline table checked against the exact mean to 1e-9 N m
    return controllers.TabulatedFeedforward(exact)


def impedance(rig: Rig, K_imp: float, B_imp: float, theta_0: float, ff) -> ImpedanceController:
    """Joint impedance on the rig's spring-torque loop; K_imp >= k_s is refused."""
    return controllers.ImpedanceController(K_imp, B_imp, theta_0, ff, k_spring=rig.k_spring, tau_max=rig.tau_max)


def controller_potential(ctrl: ImpedanceController, theta: np.ndarray) -> tuple[np.ndarray, bool]:
    """U(theta) of the controller along a run (J), and whether it includes the feedforward.

    The feedforward's part is the potential of its position part; its residual
    (gp-sgn's Coulomb band, the over-compensations) has none, so the energy it
    injects shows up as a negative passivity margin.  A feedforward without a
    potential (a user's callable) leaves only the virtual spring's.
    """
    import numpy as np

    theta = np.asarray(theta)
    total = ctrl.total_potential(theta)
    return (total, True) if total is not None else (np.asarray(ctrl.potential(theta), float), False)


def physical_energy(rig: Rig, traj) -> np.ndarray:
    """Physical part of the storage function along a run (load kinetic + gravity), J.

    See :meth:`testbed.Rig.storage_energy` for why the SEA's internal energy is out.
    """
    return rig.storage_energy(traj.theta, traj.theta_dot)
