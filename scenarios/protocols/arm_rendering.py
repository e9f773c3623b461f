"""Rendering at the tip of the two-joint arm (issue 21, "Rendering at the tip"; docs/arm.md section 9).

The arm's form of the 1-DOF zero-impedance and stiffness experiments (scenarios.zero_impedance,
scenarios.stiffness), a probe (testbed.TipProbe) pinned to the tip's pad:

* zero impedance: Cartesian impedance K = 0, B = 0 with a feedforward; the probe moves the
  tip back and forth along a line at ``speed`` m/s; the metric is the RMS of the force the
  probe feels, f = J^-T tau_ext (N), over the constant-speed stretches, per feedforward:
  none, the analytic chain gravity with every mass 10 % heavy (x1.1) and light (x0.9), the
  exact one (the floor), and the learned ``GradientFieldGP`` (``PotentialFeedforward``).
* Cartesian stiffness: a full 2 x 2 K (``commanded_stiffness``: eigenvalues and an angle)
  and B about x_0 with the learned feedforward; the probe displaces the tip quasi-statically
  along lines through x_0 in several directions and back; K is fitted from force against
  displacement by least squares over the constant-speed stretches (controllers.
  rendered_tip_stiffness, one force offset per line and direction of motion: the 1-DOF
  fit's loading and unloading branches, which take the dry friction) and compared in
  eigenvalues (relative) and principal orientation (degrees).

The learned model: ``GradientFieldGP`` on ``run_identify_arm`` samples (no pushes), the path
there and back (each pose passed in both directions, so dry friction enters the fit with
both signs and is booked as noise).  Data flow: model -> testbed -> learner -> feedforward
-> controller; the controllers see numpy only.  Computation only: no files are written.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: their modules (scipy, MuJoCo, the GPs) load on first use
import learning
import testbed

from .arm_identify import MODEL_DURATION, ArmIdentifyConfig, run_identify_arm

if TYPE_CHECKING:
    from controllers import PlanarChain, RenderedTipStiffness
    from testbed import Rig, Trajectory

__all__ = ["ZERO_FEEDFORWARDS", "arm_chain", "inverse_kinematics", "commanded_stiffness", "identification_samples",
           "learned_potential",
           "ArmZeroConfig", "ArmZeroResult", "run_arm_zero_impedance", "ArmStiffnessConfig", "ArmStiffnessResult",
           "run_arm_stiffness", "feedforwards_for"]

#: The feedforwards of the zero-impedance comparison: (name, mass scale of the analytic
#: model; None: none or learned).  "analytic+10%" / "analytic-10%": every mass 1.1x / 0.9x.
ZERO_FEEDFORWARDS = ("none", "analytic+10%", "analytic-10%", "analytic-exact", "gradient-field")
_SCALES = {"analytic+10%": 1.1, "analytic-10%": 0.9, "analytic-exact": 1.0}
#: rad: the zero-impedance line runs between the tips at these poses (elbow bent back:
#: inside the identification path's well-covered region, clear of the straight-elbow
#: singularity and the 1.5 rad range); docs/arm.md section 9.
ZERO_LINE_POSES = ((0.3, -0.8), (1.1, -0.8))
ZERO_SPEED = 0.05  # m/s at the tip: the 1-DOF protocol's 0.5 rad/s at its 0.10 m pad
SETTLE = 0.3  # s after reaching cruise left out of the metric (the coupling's transient)
#: rad: x_0 of the stiffness experiment is the tip at this pose
STIFFNESS_POSE = (0.6, -1.0)
#: N/m, degrees: the commanded K's eigenvalues and its stiff axis's angle from +x towards +z
STIFFNESS_EIGENVALUES, STIFFNESS_ANGLE = (150.0, 60.0), 30.0
STIFFNESS_B = 3.0  # N s/m, isotropic: J' B J about 0.3 N m s/rad at the shoulder
PROBE_AMPLITUDE = 0.02  # m about x_0 along each direction
PROBE_SPEED = 0.025  # m/s: B v = 0.075 N against K a of 1.2-3 N
PROBE_DIRECTIONS = (0.0, 45.0, 90.0, 135.0)  # degrees: lines through x_0, each out both ways


def arm_chain(rig: Rig) -> PlanarChain:
    """The tip's kinematics from the model: link k's next joint (the pad for the last) in
    link k's frame, (x, z) m (models/arm2.xml: (0, -0.20), (0, -0.15))."""
    m, ids = rig.model, rig.ids
    nxt = [j.load_body for j in rig.joints[1:]] + [ids.pad_body]
    return controllers.PlanarChain(tuple((float(m.body_pos[b][0]), float(m.body_pos[b][2])) for b in nxt))


def inverse_kinematics(chain: PlanarChain, x, elbow: float = -1.0) -> np.ndarray:
    """Joint angles (rad) that put the two-link tip at x (x, z) m, the elbow's sign
    ``elbow`` (-1: q2 < 0, bent back).  Links along their frame's -z, as in the arm."""
    (a1, l1), (a2, l2) = chain.offsets
    if chain.n_joints != 2 or a1 != 0.0 or a2 != 0.0:
        raise ValueError("inverse_kinematics takes two links along their -z axis (the arm's hanging chain)")
    l1, l2 = -l1, -l2
    u, w = float(x[0]), -float(x[1])  # from the hanging direction
    c2 = (u * u + w * w - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 < c2 < 1.0:
        raise ValueError(f"the point {tuple(x)} m is out of the arm's reach ({abs(l1 - l2):.3f} to {l1 + l2:.3f} m)")
    q2 = math.copysign(math.acos(c2), elbow)
    q1 = math.atan2(u, w) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return np.array([q1, q2])


def commanded_stiffness(eigenvalues, angle_deg: float) -> np.ndarray:
    """K = R diag(k_stiff, k_soft) R' (N/m), the stiff axis at ``angle_deg`` from +x towards +z."""
    k_stiff, k_soft = eigenvalues
    a = math.radians(angle_deg)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return R @ np.diag([float(k_stiff), float(k_soft)]) @ R.T


def identification_samples(seed: int = 0, duration: float = MODEL_DURATION, rig: Rig | None = None):
    """The 20 Hz samples of a there-and-back identification run of the arm (no pushes;
    ``duration`` s in all, half each way): ``run_identify_arm``'s, theta and tau (N, 2)."""
    return run_identify_arm(ArmIdentifyConfig(seed=seed, duration=duration, perturb=False, there_and_back=True),
                            rig).samples


def learned_potential(samples=None, *, seed: int = 0):
    """A ``learning.GradientFieldGP`` fitted on identification samples (default: those of
    ``identification_samples(seed)``), as a ``controllers.PotentialFeedforward``."""
    samples = samples if samples is not None else identification_samples(seed)
    return controllers.PotentialFeedforward(learning.GradientFieldGP().fit(samples.theta, samples.tau))


def feedforwards_for(rig: Rig, names, learned=None) -> dict:
    """name -> feedforward (None for "none"); "gradient-field" needs ``learned``."""
    out = {}
    for name in names:
        if name == "gradient-field":
            if learned is None:
                raise ValueError("the gradient-field feedforward needs a fitted model: pass learned_potential(...)")
            out[name] = learned
        elif name in _SCALES:
            out[name] = controllers.ChainGravity(rig.link_moments, _SCALES[name])
        elif name == "none":
            out[name] = None
        else:
            raise ValueError(f"unknown feedforward {name!r}; choose from {', '.join(ZERO_FEEDFORWARDS)}")
    return out


def _tip_run(rig: Rig, ctrl, probe, seed: int, chain) -> tuple[Trajectory, np.ndarray, np.ndarray]:
    """One run with the tip probe from rest at its first point: (traj, tip x (N, 2) m,
    the probe's force on the tip (N, 2) N)."""
    theta_init = inverse_kinematics(chain, probe.position[0])
    traj = testbed.run(rig, ctrl, len(probe) * rig.dt, seed=seed, theta_init=theta_init, probe=probe)
    x = np.array([chain.tip(q) for q in traj.theta])
    return traj, x, controllers.tip_forces(chain, traj.theta, traj.tau_ext)


# ------------------------------------------------------------------ zero impedance
@dataclass(frozen=True)
class ArmZeroConfig:
    """seed : sensor noise; cycles : back-and-forth sweeps of the line; speed : m/s;
    line_poses : rad, the line's ends as the tips at two poses; feedforwards : names
    (ZERO_FEEDFORWARDS)."""

    seed: int = 0
    cycles: int = 1
    speed: float = ZERO_SPEED
    line_poses: tuple = ZERO_LINE_POSES
    feedforwards: tuple = ZERO_FEEDFORWARDS

    def __post_init__(self):
        if not (isinstance(self.cycles, int) and self.cycles >= 1):
            raise ValueError(f"cycles must be an integer >= 1, got {self.cycles!r}")
        if not 0 < self.speed <= 0.2:
            raise ValueError(f"speed must be in (0, 0.2] m/s (quasi-static at the tip), got {self.speed}")


@dataclass(frozen=True)
class ArmZeroResult:
    """rms_force / max_force : N per feedforward over the metric's samples (the constant-
    speed stretches less SETTLE s); line : its ends (x, z) m; trajectories by name."""

    config: ArmZeroConfig
    rms_force: dict
    max_force: dict
    line: tuple
    runs: dict = field(repr=False)


def run_arm_zero_impedance(config: ArmZeroConfig, learned=None, rig: Rig | None = None, *,
                           made: dict | None = None) -> ArmZeroResult:
    """Every feedforward of ``config`` rendering zero impedance at the tip; ``made``: name ->
    feedforward built by the caller instead (benchmarks/eval_arm_residuals.py), in its order."""
    rig = rig if rig is not None else testbed.Rig(testbed.ARM2_MODEL_PATH)
    chain = arm_chain(rig)
    a, b = (chain.tip(np.array(q, float)) for q in config.line_poses)
    probe = testbed.TipProbe.through([a] + [b, a] * config.cycles, config.speed, rig.dt)
    mask = probe.cruise.copy()
    for s in np.flatnonzero(np.diff(probe.cruise.astype(int)) == 1) + 1:
        mask[s: s + int(round(SETTLE / rig.dt))] = False
    rms, peak, runs = {}, {}, {}
    for name, ff in (made if made is not None else feedforwards_for(rig, config.feedforwards, learned)).items():
        ctrl = controllers.CartesianImpedance(chain, np.zeros((2, 2)), np.zeros((2, 2)), a, ff,
                                              tau_max=float(min(rig.tau_max)))
        traj, x, f = _tip_run(rig, ctrl, probe, config.seed, chain)
        norm = np.hypot(f[:, 0], f[:, 1])
        rms[name], peak[name] = controllers.rms_over(norm, mask), float(norm[mask].max())
        runs[name] = (traj, x, f, mask)
    return ArmZeroResult(config, rms, peak, (tuple(a), tuple(b)), runs)


# ------------------------------------------------------------------ Cartesian stiffness
@dataclass(frozen=True)
class ArmStiffnessConfig:
    """eigenvalues : N/m (stiff, soft); angle : degrees of the stiff axis; B : N s/m
    (isotropic); pose : rad, x_0 is the tip there; seed : sensor noise; amplitude : m;
    speed : m/s; directions : degrees of the probe's lines through x_0."""

    eigenvalues: tuple = STIFFNESS_EIGENVALUES
    angle: float = STIFFNESS_ANGLE
    B: float = STIFFNESS_B
    pose: tuple = STIFFNESS_POSE
    seed: int = 0
    amplitude: float = PROBE_AMPLITUDE
    speed: float = PROBE_SPEED
    directions: tuple = PROBE_DIRECTIONS

    def __post_init__(self):
        if not all(np.isfinite(k) and k > 0 for k in self.eigenvalues) or len(self.eigenvalues) != 2:
            raise ValueError(f"eigenvalues must be two stiffnesses > 0 N/m, got {self.eigenvalues!r}")
        if len(self.directions) < 2:
            raise ValueError("probe in at least two directions: one line cannot give a 2 x 2 matrix")
        if not 0 < self.amplitude <= 0.05:
            raise ValueError(f"amplitude must be in (0, 0.05] m (small against the 0.35 m reach), got {self.amplitude}")

    @property
    def K(self) -> np.ndarray:
        """The commanded stiffness, N/m."""
        return commanded_stiffness(self.eigenvalues, self.angle)


@dataclass(frozen=True)
class ArmStiffnessResult:
    """K_commanded (N/m), x_0 (m), the fit (controllers.RenderedTipStiffness);
    eigenvalue_errors : relative, (soft, stiff) as ascending; angle_error : degrees;
    joint_stiffness : J' K J at x_0 (N m/rad), against the springs' k_s."""

    config: ArmStiffnessConfig
    K_commanded: np.ndarray
    x_0: np.ndarray
    fit: RenderedTipStiffness
    eigenvalue_errors: np.ndarray
    angle_error: float
    joint_stiffness: np.ndarray
    traj: Trajectory = field(repr=False)
    used: np.ndarray = field(repr=False)


def _probe_points(x_0: np.ndarray, amplitude: float, directions) -> list:
    """x_0, then for each direction d: x_0 + a d, x_0 - a d, x_0."""
    pts = [x_0]
    for deg in directions:
        d = amplitude * np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
        pts += [x_0 + d, x_0 - d, x_0]
    return pts


def _branches(probe, directions) -> np.ndarray:
    """Per step: 2 k for moving along direction k's +d, 2 k + 1 along -d (the probe's own
    motion; -1 at rest): each line's loading and unloading branch."""
    v = np.diff(probe.position, axis=0, append=probe.position[-1:])
    d = np.array([[math.cos(math.radians(a)), math.sin(math.radians(a))] for a in directions])
    along = v @ d.T  # (N, lines)
    k = np.argmax(np.abs(along), axis=1)
    out = 2 * k + (along[np.arange(len(v)), k] < 0)
    out[np.hypot(v[:, 0], v[:, 1]) == 0] = -1
    return out


def run_arm_stiffness(config: ArmStiffnessConfig, feedforward=None, rig: Rig | None = None) -> ArmStiffnessResult:
    """Render config.K about x_0 with ``feedforward`` (e.g. learned_potential()) and fit it."""
    rig = rig if rig is not None else testbed.Rig(testbed.ARM2_MODEL_PATH)
    chain = arm_chain(rig)
    q_0 = np.array(config.pose, float)
    x_0, J = chain.tip(q_0), chain.jacobian(q_0)
    K = config.K
    joint_k = J.T @ K @ J
    k_s = float(min(rig.k_springs))
    if np.linalg.eigvalsh(joint_k).max() >= k_s:
        raise ValueError(f"J' K J at x_0 reaches {np.linalg.eigvalsh(joint_k).max():.1f} N m/rad, not below the "
                         f"springs' {k_s} N m/rad (an SEA renders stiffness below its spring's): lower K")
    probe = testbed.TipProbe.through(_probe_points(x_0, config.amplitude, config.directions), config.speed, rig.dt)
    ctrl = controllers.CartesianImpedance(chain, K, config.B * np.eye(2), x_0, feedforward,
                                          tau_max=float(min(rig.tau_max)))
    traj, x, f = _tip_run(rig, ctrl, probe, config.seed, chain)
    use = probe.cruise[: len(traj)].copy()  # constant speed: no reversal, stiction or ramp in the fit
    use[: int(round(0.5 / rig.dt))] = False  # the coupling's start
    fit = controllers.rendered_tip_stiffness(x, f, x_0, use, _branches(probe, config.directions)[: len(traj)])
    w_cmd, angle_cmd = controllers.principal_axes(K)
    return ArmStiffnessResult(config, K, x_0, fit, (fit.eigenvalues - w_cmd) / w_cmd,
                              controllers.angle_difference(fit.angle, angle_cmd), joint_k, traj, use)
