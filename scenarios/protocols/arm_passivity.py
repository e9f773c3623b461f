"""Passivity on the two-joint MuJoCo arm (issue 21, "Passivity on the arm"; docs/arm.md section 12).

The arm's form of ``scenarios.passivity``: joint impedance (K_JOINT, B_JOINT per joint:
the 1-DOF scenario's K_imp 3.5 N m/rad, B_imp 0.1 N m s/rad at each joint) about
SET_POSE with each feedforward of ARM_FEEDFORWARDS, in three kinds of run:

* strikes: short force impulses at the tip's pad (STRIKES: 10 ms raised-cosine pulses
  through ``testbed.TipHand``, a mallet's impulse without the free mallet body, whose
  throw follows the actuator's circle);
* a wall: the impedance pulls the tip from WALL_START into the fixed board of
  models/arm2_wall_scene.xml (face at x = 0.060 m, short of the set point's tip at
  0.20 m), the impact and the press that follows;
* free ring-downs from displaced states (RING_DOWNS), nothing touching the arm.

Per run the port energy E(t) in joint space, tau_ext . theta_dot (``controllers.
joint_step_power``), and at the tip, f . x_dot (``tip_step_power``: for the strikes f
the impulse's own world force, for the others J^-T tau_ext; x_dot = J theta_dot), and the
storage S(t): the links' kinetic and gravity energy (``testbed.chain_storage``), the
impedance spring's and the feedforward's potential (``total_potential``; a curl has
none: only its gradient part is booked), and a tank's level.  The verdict is the
1-DOF's interval check (``controllers.interval_check``, Willems' inequality over every
interval) at the 1-DOF tolerance TOL; a feedforward is passive when every run passes.

The feedforwards: none; the learned ``GradientFieldGP`` (``PotentialFeedforward``); the
same plus a planted curl k [-(q2 - q2_0), q1 - q1_0] (CURL_K N m/rad: no potential, it
makes 2 k A J around a loop of area A rad^2); the curl as the residual of a
``VectorEnergyTank`` around the learned gradient field, and of a ``VectorCreditTank`` (the
same with the dissipation credit, ``testbed.ChainEnergy`` the load's energy), both budgeting
``tank_horizon`` steps of predicted work (the 1-DOF rule for the torque loop's settling).
Computation only: no files.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: their modules (scipy, MuJoCo, the GPs) load on first use
import testbed

from .arm_rendering import arm_chain, identification_samples, learned_potential
from .arm_identify import MODEL_DURATION
from .impedance import B_IMP, K_IMP
from .passivity import TOL  # J: the passivity experiment's tolerance, one source

if TYPE_CHECKING:
    from controllers import IntervalVerdict, VectorTankHistory
    from testbed import Rig, Trajectory

__all__ = ["ARM_FEEDFORWARDS", "K_JOINT", "B_JOINT", "SET_POSE", "CURL_K", "TOL", "STRIKES", "WALL_START",
           "RING_DOWNS", "WALL_MODEL", "tank_horizon", "CurlFeedforward", "ArmPassivityConfig", "ArmPassivityRun",
           "ArmPassivityResult", "run_arm_passivity", "simulate_arm_passivity"]

ARM_FEEDFORWARDS = ("none", "gradient-field", "curl", "curl+tank", "curl+credit")
K_JOINT, B_JOINT = (K_IMP, K_IMP), (B_IMP, B_IMP)  # N m/rad, N m s/rad: the 1-DOF passivity test's, per joint
SET_POSE = (0.9, -0.6)  # rad: theta_0, tip at (0.201, -0.268) m; elbow bent, clear of the limits
#: N m/rad.  Tuned on seed 0 (scenarios/protocols/tuning.py): at 2 the damping takes most of it (a
#: ring-down 0.012 J over), at 5 the ring-down diverges into saturation; 3 is active on
#: the wall and the ring-downs, still stable.
CURL_K = 3.0
TANK_CAPACITY = 0.05  # J: VectorEnergyTank's default
#: (onset s, peak N, direction degrees from +x towards +z) of each 10 ms pulse
STRIKES = ((0.5, 10.0, 17.0), (2.0, 15.0, 143.0), (3.5, 8.0, 229.0))
STRIKE_S, STRIKE_RAMP, STRIKE_RUN = 0.01, 0.004, 5.0
WALL_START, WALL_RUN = (0.3, -0.6), 4.0  # rad (tip at x = 0.015 m), s
#: (offset from SET_POSE rad, theta_dot_init rad/s) of each ring-down, RING_RUN s long
RING_DOWNS = (((0.2, -0.2), (0.0, 1.0)), ((-0.3, 0.3), (1.5, -1.0)))
RING_RUN = 4.0
WALL_MODEL = "arm2_wall_scene.xml"  # in models/, beside arm2_scene.xml


class CurlFeedforward:
    """tau_ff = position(theta) + k [-(q2 - c2), q1 - c1] (N m): a planted non-conservative
    field.  ``potential`` books the position part's only: the curl has none."""

    name = "curl"
    has_residual = True

    def __init__(self, position, k: float, centre):
        self.position, self.k, self.centre = position, float(k), np.asarray(centre, float)

    def curl(self, theta, theta_dot=None) -> np.ndarray:
        d = np.asarray(theta, float) - self.centre
        return self.k * np.array([-d[1], d[0]])

    def __call__(self, theta, theta_dot) -> np.ndarray:
        return np.asarray(self.position(theta, theta_dot), float) + self.curl(theta)

    def potential(self, theta) -> np.ndarray:
        return self.position.potential(theta)


@dataclass(frozen=True)
class ArmPassivityConfig:
    """seed : sensor noise and the learned model's identification run; feedforwards :
    names (ARM_FEEDFORWARDS); identification_s : s of the there-and-back identification
    run the gradient field is fitted on (scenarios.protocols.arm_identify.MODEL_DURATION, 33)."""

    seed: int = 0
    feedforwards: tuple = ARM_FEEDFORWARDS
    identification_s: float = MODEL_DURATION

    def __post_init__(self):
        bad = [f for f in self.feedforwards if f not in ARM_FEEDFORWARDS]
        if bad or not self.feedforwards:
            raise ValueError(f"unknown feedforward(s) {bad}; choose from {', '.join(ARM_FEEDFORWARDS)}")
        if not 4.0 <= self.identification_s <= 120.0:
            raise ValueError(f"identification_s must be in [4, 120] s, got {self.identification_s}")


@dataclass(frozen=True)
class ArmPassivityRun:
    """One run: kind ("strikes", "wall", "ring-down k"); port energy in joint space and at
    the tip, storage (J per sample); the interval verdict; the tank's history or None;
    loop_work (J per sample, from 0): the work of the torque loop's tracking error,
    (tau_spring - tau_des) . theta_dot, which the storage (an ideal torque source) does
    not book; over the verdict's worst interval it is ``loop_work_worst``."""

    kind: str
    traj: Trajectory = field(repr=False)
    energy: np.ndarray = field(repr=False)
    energy_tip: np.ndarray = field(repr=False)
    storage: np.ndarray = field(repr=False)
    verdict: IntervalVerdict
    tank: VectorTankHistory | None = field(default=None, repr=False)
    loop_work: np.ndarray | None = field(default=None, repr=False)

    @property
    def loop_work_worst(self) -> float:
        """J of tracking-error work over the verdict's worst interval (t1, t2)."""
        t = self.traj.t
        i1, i2 = (int(np.searchsorted(t, x - 1e-12)) for x in (self.verdict.t1, self.verdict.t2))
        return float(self.loop_work[i2] - self.loop_work[i1])


@dataclass(frozen=True)
class ArmPassivityResult:
    """runs[name] : the runs of each feedforward; passive[name] : every run passed."""

    config: ArmPassivityConfig
    runs: dict
    passive: dict


def _strikes(dt: float):
    eps = tuple(testbed.HandEpisode(t, STRIKE_S, peak, "smooth") for t, peak, _ in STRIKES)
    return testbed.TipHand(testbed.HandPerturbation(eps, STRIKE_RAMP), tuple(math.radians(a) for _, _, a in STRIKES))


def simulate_arm_passivity(rig: Rig, ff, kind: str, *, seed: int = 0, duration: float | None = None,
                      theta_init=SET_POSE, theta_dot_init=(0.0, 0.0), hand=None) -> ArmPassivityRun:
    """One run under joint impedance about SET_POSE with ``ff`` and its verdict."""
    chain = arm_chain(rig)
    ctrl = controllers.JointImpedance(np.diag(K_JOINT), np.diag(B_JOINT), SET_POSE, ff, tau_max=float(min(rig.tau_max)))
    traj = testbed.run(rig, ctrl, duration, seed=seed, theta_init=theta_init, theta_dot_init=theta_dot_init, hand=hand)
    E = controllers.step_energy(traj.t, controllers.joint_step_power(traj.tau_ext, traj.theta_dot))
    x_dot = np.einsum("nij,nj->ni", np.array([chain.jacobian(q) for q in traj.theta]), traj.theta_dot)
    f = traj.f_hand[:, [0, 2]] if hand is not None else controllers.tip_forces(chain, traj.theta, traj.tau_ext)
    E_tip = controllers.step_energy(traj.t, controllers.tip_step_power(f, x_dot))
    U = ctrl.total_potential(traj.theta)
    history = ff.history() if hasattr(ff, "history") else None
    S = testbed.chain_storage(rig, traj.theta, traj.theta_dot) + U + (0.0 if history is None else history.tank)
    loop = controllers.step_energy(traj.t, controllers.joint_step_power(traj.tau_spring - traj.tau_des, traj.theta_dot))
    return ArmPassivityRun(kind, traj, E, E_tip, S, controllers.interval_check(traj.t, E, S, TOL), history, loop)


def tank_horizon(rig: Rig) -> int:
    """Steps of predicted work the tanks budget: ``EnergyTank.horizon_steps``'s rule (the loop's
    settling t_s, a factor 2) for the law's fastest mode about SET_POSE, omega^2 the largest
    eigenvalue of M^-1 K (M the links' inertia there, from ``testbed.chain_storage``)."""
    q, e = np.array([SET_POSE] * 3), np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    k = testbed.chain_storage(rig, q, e) - testbed.chain_storage(rig, q, 0.0 * e)  # 1/2 e' M e
    M = np.array([[2 * k[0], k[2] - k[0] - k[1]], [k[2] - k[0] - k[1], 2 * k[1]]])
    omega2 = float(np.max(np.linalg.eigvals(np.linalg.solve(M, np.diag(K_JOINT))).real))
    return controllers.EnergyTank.horizon_steps(omega2, rig.dt, 1.0, 0.0)  # sqrt((K + 0) / 1) = omega


def _feedforward(name: str, learned, rig: Rig):
    if name == "none":
        return None
    if name == "gradient-field":
        return learned
    curl = CurlFeedforward(learned, CURL_K, SET_POSE)
    if name == "curl":
        return curl
    if name == "curl+tank":
        return controllers.VectorEnergyTank(learned, curl.curl, dt=rig.dt, capacity=TANK_CAPACITY,
                                            horizon=tank_horizon(rig))
    return controllers.VectorCreditTank(learned, curl.curl, dt=rig.dt, capacity=TANK_CAPACITY,
                                        horizon=tank_horizon(rig), energy=testbed.ChainEnergy(rig))


def wall_rig() -> Rig:
    """The arm before its wall (models/arm2_wall_scene.xml beside models/arm2_scene.xml)."""
    return testbed.Rig(testbed.ARM2_MODEL_PATH.parent / WALL_MODEL)


def run_arm_passivity(config: ArmPassivityConfig, learned=None, rigs=None, progress=None) -> ArmPassivityResult:
    """Every feedforward of ``config`` on strikes, the wall and the ring-downs.  ``learned``:
    a PotentialFeedforward (default: fitted here); ``rigs``: (plain rig, wall rig)."""
    plain, walled = rigs if rigs is not None else (testbed.Rig(testbed.ARM2_MODEL_PATH), wall_rig())
    if learned is None and set(config.feedforwards) - {"none"}:
        learned = learned_potential(identification_samples(config.seed, config.identification_s, plain))
    note = progress.note if progress is not None else (lambda text: None)
    runs, passive = {}, {}
    for name in config.feedforwards:
        out = [simulate_arm_passivity(plain, _feedforward(name, learned, plain), "strikes", seed=config.seed,
                                 duration=STRIKE_RUN, hand=_strikes(plain.dt)),
               simulate_arm_passivity(walled, _feedforward(name, learned, walled), "wall", seed=config.seed,
                                 duration=WALL_RUN, theta_init=WALL_START)]
        for k, (offset, speed) in enumerate(RING_DOWNS):  # a fresh tank for every run
            out.append(simulate_arm_passivity(plain, _feedforward(name, learned, plain), f"ring-down {k + 1}",
                                         seed=config.seed, duration=RING_RUN,
                                         theta_init=np.add(SET_POSE, offset), theta_dot_init=speed))
        runs[name], passive[name] = tuple(out), all(r.verdict.passive for r in out)
        note(f"arm passivity: {name} {'passive' if passive[name] else 'ACTIVE'} (worst "
             f"{max(r.verdict.max_violation for r in out):.4f} J)")
    return ArmPassivityResult(config, runs, passive)
