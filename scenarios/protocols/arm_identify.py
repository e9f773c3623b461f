"""The identification protocol on an n-joint rig (issue 21 item 2; `sea run identify --robot arm2`).

As ``sea run identify`` for the actuator (docs/design.md section 3): high-gain PD
position control per joint follows a quasi-static path that covers the workspace
(testbed.PathReference: two incommensurate sines per joint) while a simulated hand
pushes the tip's contact pad in random directions (testbed.TipHand); the measured
signals are filtered and downsampled to 20 Hz with per-joint columns (N, n), one
perturbed label per sample, and the per-joint ground truth tau_ext = J(q)^T f.
Computation only: no files are written (the vector dataset file is the learning item's).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import learning  # lazy packages: the GPs load on first use
import testbed  # lazy packages: their modules (scipy, MuJoCo, the GPs) load on first use

from ..identify import AMPLITUDE, PASS_PERIOD

if TYPE_CHECKING:
    from testbed import IdentificationSamples, Rig, Trajectory
    from testbed import PathReference, ThereAndBack
    from testbed import TipHand

__all__ = ["ArmIdentifyConfig", "ArmIdentifyResult", "run_identify_arm", "PERIOD", "DURATION", "MODEL_DURATION",
           "separation_rates", "separate"]

#: s: the path's base period, the actuator protocol's.
PERIOD = PASS_PERIOD
#: s of a pushed identification run for the separation: six base periods, 990 samples at 20 Hz.
#: Four (33 s, 660 samples) until 2026-12-24; six chosen on ARM_SEPARATION_SEEDS as the shortest
#: whose caught and kept means both clear 0.95 by two points (docs/arm.md section 10).
DURATION = 6 * PERIOD
#: s of the unpushed there-and-back runs the arm's learned gradient field is fitted on for the
#: rendering and passivity scenarios: four base periods, where their checks were set (sections 9, 12).
MODEL_DURATION = 4 * PERIOD

#: N m/rad, N m s/rad per joint: the actuator protocol's PD (scenarios.identify: 20, 0.5 on
#: its 7.8e-3 kg m^2 load) at the shoulder; at the elbow scaled to its smaller inertia
#: (3.0e-3 kg m^2 at rest): 0.5 N m s/rad there made the elbow ring against its spring
#: (3000 rad/s^2 in a 3 s trial, seed 1).  Chosen by trial, not tuned further.
PD_KP, PD_KD = (20.0, 8.0), (0.5, 0.2)


@dataclass(frozen=True)
class ArmIdentifyConfig:
    """seed : every random draw (pushes, their directions, sensor noise); duration : s;
    period : s, the path's base period; amplitude : rad per joint (the path's two sines
    together); perturb : tip pushes on or off; push_amplitude : (low, high) N of a
    push; model : MJCF scene (None: models/arm2_scene.xml); there_and_back : the path
    to duration / 2 and back the same way (testbed.exploration.ThereAndBack: each pose
    passed in both directions, docs/arm.md section 9)."""

    seed: int = 0
    duration: float = DURATION
    period: float = PERIOD
    amplitude: float = AMPLITUDE  # rad, the actuator protocol's
    perturb: bool = True
    push_amplitude: tuple[float, float] = (0.3, 2.5)
    model: Path | None = None
    there_and_back: bool = False

    def __post_init__(self):
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not self.duration > 0:
            raise ValueError(f"duration must be a positive number of seconds, got {self.duration!r}")


@dataclass(frozen=True)
class ArmIdentifyResult:
    """The 1 kHz trajectory, the 20 Hz samples ((N, n) columns), the hand (None without
    pushes) and the path followed."""

    config: ArmIdentifyConfig
    traj: Trajectory = field(repr=False)
    samples: IdentificationSamples = field(repr=False)
    hand: TipHand | None
    reference: PathReference | ThereAndBack


class _JointPD:
    """tau_des = Kp (q_ref(t) - q) + Kd (q_dot_ref(t) - q_dot) per joint, saturated at
    each drive's limit; no feedforward (the data must show the raw joint torques).  In plain
    floats, joint by joint: the same operations as the arrays' elementwise ones, so the same
    values, at a fifth of the cost per call (numpy's per-call overhead on arrays of 2)."""

    def __init__(self, kp, kd, reference, tau_max):
        n = len(np.atleast_1d(tau_max))
        self.kp, self.kd = (np.broadcast_to(np.asarray(g, float), (n,)).tolist() for g in (kp, kd))
        self.ref, self.tau_max = reference, np.broadcast_to(np.asarray(tau_max, float), (n,)).tolist()

    def __call__(self, t: float, q, q_dot) -> list:
        r, rv = self.ref.state(t)
        return [min(max(kp * (a - x) + kd * (b - v), -m), m)
                for kp, kd, a, b, x, v, m in zip(self.kp, self.kd, r, rv, q.tolist(), q_dot.tolist(), self.tau_max)]


def run_identify_arm(config: ArmIdentifyConfig, rig: Rig | None = None) -> ArmIdentifyResult:
    """Run the protocol on ``rig`` (default: a fresh rig of ``config.model``)."""
    rig = rig if rig is not None else testbed.Rig(config.model or testbed.ARM2_MODEL_PATH)
    ref = testbed.PathReference.covering(rig.n, config.period, config.amplitude)
    if config.there_and_back:
        ref = testbed.ThereAndBack(ref, 0.5 * config.duration)
    rng = np.random.default_rng(config.seed)
    hand = (testbed.TipHand.random(config.duration, rng, amplitude=tuple(config.push_amplitude)) if config.perturb
            else None)
    noise_seed = int(rng.integers(2**31))
    if rig.n != len(PD_KP):
        raise ValueError(f"run_identify_arm has PD gains for {len(PD_KP)} joints; the rig has {rig.n}")
    pd = _JointPD(PD_KP, PD_KD, ref, np.atleast_1d(rig.tau_max))
    traj = testbed.run(rig, pd, config.duration, seed=noise_seed, hand=hand)
    samples = testbed.downsample(traj, thresholds=testbed.LabelThresholds())
    return ArmIdentifyResult(config, traj, samples, hand, ref)


def separation_rates(labels, truth) -> dict:
    """kept: share of truly unperturbed samples labelled 0; caught: of perturbed labelled 1."""
    flagged = np.asarray(labels).astype(bool)
    return dict(kept=float(1.0 - flagged[truth == 0].mean()), caught=float(flagged[truth == 1].mean()))


def separate(samples) -> tuple[dict, object]:
    """``learning.VectorSeparation`` on an identification run's samples, ``VectorOracle`` (told
    the true nominal set) beside it: (kept and caught of both, the samples, the pushed ones,
    the SEM's iterations; the fitted SEM)."""
    s = samples
    X = learning.joint_features(s.theta, s.theta_dot, s.theta_ddot)
    sem, oracle = learning.VectorSeparation().fit(X, s.tau), learning.VectorOracle().fit(X, s.tau, s.label)
    return dict(sem=separation_rates(sem.labels_, s.label), oracle=separation_rates(oracle.labels_, s.label),
                samples=int(len(s.t)), perturbed=int(np.sum(s.label == 1)), iterations=int(sem.n_iter_)), sem
