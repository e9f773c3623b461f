"""``sea run identify``: the paper's identification run (Section VII, docs/design.md section 3).

High-gain PD position control sweeps the load quasi-statically over the range of
motion in both directions while a simulated hand pushes the contact site now and
then; the measured signals are filtered and downsampled to 20 Hz and labelled from
the force sensor.  ``sea run identify`` writes (scenarios.report.identify) ``dataset.npz`` (the contract of docs/design.md section 5),
``summary.json``, ``identification.png`` and ``recording.rrd``.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import controllers  # lazy packages: scipy and MuJoCo are imported when first used
import testbed
from learning import MIN_SAMPLES, Dataset  # numpy only (learning.dataset)
# numpy only (testbed.payloads imports MuJoCo where it needs it): --payloads is checked while parsing
from testbed.payloads import PayloadError, check_masses
from testbed.sensors import SensorModel  # numpy only: the defaults of the sensor knobs

if TYPE_CHECKING:
    from testbed import HandPerturbation, IdentificationSamples, PayloadSchedule, Rig, Trajectory

from .cli import estimate
from .cli.common import UsageError, check_seed
from .cli.registry import scenario_main
from .sweep.knobs import (amplitude_range, check_knobs, choice, divides_rate, model_file, number, path_to_spec,
                          sweepable)

# The deferred import (the ODE plant, which imports scipy) is in run_identify:
# `sea run` and `sea sweep` build this module's Config to refuse bad input before any numerics
# (docs/cli.md, "Fast answers").

NAME = "identify"
__all__ = ["NAME", "IdentifyConfig", "IdentifyResult", "run_identify", "main"]

#: s per pass: the paper's period (1.3 sin(2 pi t / 8.25 s), docs/design.md section 3).
PASS_PERIOD = 8.25
#: Sweeps of the range: three, so that every (theta, direction) region is crossed three times and one
#: pushed pass cannot trade places with the clean one (the paper's two: docs/learning.md "The default
#: protocol: three passes"; scenarios.protocols.tuning.FAMILY_SEEDS).
PASSES = 3
#: s: PASSES periods, 495 samples at 20 Hz (the paper's run is 16.5 s, 330 samples: ``--passes 2 --duration 16.5``).
DEFAULT_DURATION = PASSES * PASS_PERIOD
QUICK_DURATION = DEFAULT_DURATION  # the default already runs in seconds; --quick keeps the protocol
PD_KP, PD_KD = 20.0, 0.5  # N m/rad, N m s/rad: "high gain" against 0.8 N m pushes (0.04 rad)


#: Sweep amplitude (rad) of the exploration reference: inside the +-1.5 rad range.
AMPLITUDE = 1.3  # testbed.ExplorationReference.amplitude (a literal: parsing must not import MuJoCo)
#: With payload changes: a longer run (about 1000 samples) and one pass per 8.25 s,
#: the paper run's period; one change per 12 s, at least one period apart, so that
#: every mode stays on for a whole sweep of the range both ways (its GP then covers
#: the range; with 5 s dwells a mode's GP missed directions and the payload-switch
#: oracle did worse than the estimator that avoided it).
PAYLOAD_DURATION = 50.0  # s
PAYLOAD_PERIOD = PASS_PERIOD  # s per pass
PAYLOAD_SWITCH_EVERY = 12.0  # s
PAYLOAD_MIN_DWELL = PASS_PERIOD  # s
#: N m: the range of the hand's |amplitude| (docs/design.md section 3).
PUSH_AMPLITUDE = (0.1, 0.8)
#: Share of time pushed: the protocol's 25-35 % (docs/design.md section 3).
PUSH_DUTY = 0.30  # -
#: The plants identify runs: the MuJoCo rig, or the independent ODE plant (testbed.ode_plant).
PLANTS = ("rig", "ode")
#: testbed.HAND_SHAPES (a literal: parsing must not import the rig); testbed.ode_plant has the same four.
PUSH_SHAPES = ("smooth", "ramp-release", "trapezoid", "step")
#: The plant family's factors (IdentifyConfig fields, ``_scale``).
FAMILY_SCALES = ("inertia_scale", "mgr_scale", "coulomb_scale", "load_friction_scale", "stribeck_scale",
                 "stribeck_speed_scale", "viscous_scale", "torque_kp_scale", "torque_kd_scale",
                 "velocity_filter_scale")


def _scale(meaning: str, *, zero_ok: bool = False):
    """A plant-family factor, 1 by default (0 switches the term off where ``zero_ok``)."""
    return sweepable(1.0, number(0.0, 20.0, lo_open=not zero_ok), f"factor on the plant's {meaning}")


#: s: the rig's dataset filter window (testbed.downsample's default).
FILTER_WINDOW = 0.101


@dataclass(frozen=True)
class IdentifyConfig:
    """The identification protocol (docs/design.md section 3); SI units.

    seed : every random draw (hand episodes, sensor noise); duration : s; passes : full
    sweeps of the range; amplitude : rad; perturb : hand pushes on or off; model :
    MJCF file (None: the default model); payloads : the modes' masses (kg, None: no
    payloads); switches : payload changes at seeded times (None: one per 12 s).

    The rig's knobs a robustness sweep turns (``sea sweep``; the defaults are the
    reference protocol, unchanged): push_amplitude : (low, high) N m, the range of
    the hand's |amplitude|; release_share : probability (0-1) that a push is a slow
    ramp with a sudden release; torque_noise : N m, std of the spring-torque
    sensor's white noise; encoder_bits : counts per revolution 2**bits; rate_hz :
    Hz, the dataset's sample rate (a whole division of the 1 kHz control rate);
    friction_scale : factor on the load's dry (Coulomb and Stribeck) and viscous
    friction.

    The plant family (issue 18; every scale 1 and plant "rig" is the reference):
    plant : "rig" (MuJoCo) or "ode" (testbed.ode_plant, an independent simulator);
    inertia_scale, mgr_scale : factors on the load's inertia and m g r (plant "ode"
    only: the rig's come from its model file); coulomb_scale, load_friction_scale,
    stribeck_scale, stribeck_speed_scale, viscous_scale : factors on the load
    friction's Coulomb base, its growth with the gravity load, the Stribeck excess
    (static over Coulomb minus 1), the Stribeck speed and the viscous term (on top of
    friction_scale); torque_bias : N m, constant offset of the torque reading (the
    rig: added to the logged reading, its torque loop sees none); torque_kp_scale,
    torque_kd_scale : factors on the torque loop's gains; velocity_filter_scale :
    factor on the velocity filters' time constants (the dataset filter's window, the
    controller's velocity low-pass); push_shape : the shape of the pushes that are not
    ramp-release (testbed.HAND_SHAPES); push_duty : the share of time pushed.
    """

    seed: int = 0
    duration: float = sweepable(DEFAULT_DURATION, number(0.0, lo_open=True), "identification run, s")
    passes: int = sweepable(PASSES, number(1, integer=True), "full sweeps of the range of motion")
    amplitude: float = AMPLITUDE
    perturb: bool = True
    model: Path | None = sweepable(None, model_file, "MJCF scene file ('' = the default model)",
                                   to_spec=path_to_spec)
    payloads: tuple[float, ...] | None = None
    switches: int | None = None
    allow_large: bool = False
    push_amplitude: tuple[float, float] = sweepable(
        PUSH_AMPLITUDE, amplitude_range, "hand push |amplitude|, N m: a number (every push) or [low, high]",
        to_spec=list)
    release_share: float = sweepable(0.0, number(0.0, 1.0), "share of pushes that are slow ramps released at once, 0-1")
    torque_noise: float = sweepable(SensorModel.tau_noise, number(0.0, 1.0), "spring-torque sensor noise std, N m")
    encoder_bits: int = sweepable(SensorModel.encoder_bits, number(8, 32, integer=True),
                                  "encoder resolution, bits per revolution")
    rate_hz: float = sweepable(20.0, divides_rate, "dataset sample rate, Hz (divides 1000)")
    friction_scale: float = sweepable(1.0, number(0.0, 20.0, lo_open=True),
                                      "factor on the load's dry and viscous friction")
    plant: str = sweepable("rig", choice(*PLANTS), "rig (MuJoCo) or ode (the independent ODE plant, testbed/ode_plant.py)")
    inertia_scale: float = _scale("load inertia (plant ode)")
    mgr_scale: float = _scale("m g r (plant ode)")
    coulomb_scale: float = _scale("Coulomb base")
    load_friction_scale: float = _scale("friction growth with the gravity load", zero_ok=True)
    stribeck_scale: float = _scale("Stribeck excess", zero_ok=True)
    stribeck_speed_scale: float = _scale("Stribeck speed")
    viscous_scale: float = _scale("viscous friction", zero_ok=True)
    torque_bias: float = sweepable(0.0, number(-1.0, 1.0), "constant offset of the spring-torque reading, N m")
    torque_kp_scale: float = _scale("torque-loop Kp")
    torque_kd_scale: float = _scale("torque-loop Kd", zero_ok=True)
    velocity_filter_scale: float = _scale("velocity filters' time constants")
    push_shape: str = sweepable("smooth", choice(*PUSH_SHAPES), "shape of the pushes that are not ramp-release")
    push_duty: float = sweepable(PUSH_DUTY, number(0.05, 0.8), "share of the time pushed")

    def __post_init__(self):
        check_seed(self.seed)
        if self.payloads is not None:
            try:
                object.__setattr__(self, "payloads", check_masses(self.payloads))
            except PayloadError as exc:
                raise UsageError(f"--payloads: {exc}") from None
        if self.switches is not None and (self.payloads is None or self.switches < 0):
            raise UsageError("--switches needs --payloads and a count >= 0")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise UsageError(f"--duration must be a positive number of seconds, got {self.duration}")
        # refused past the stated limits unless --allow-large (scenarios.cli.estimate, docs/cli.md)
        estimate.check(estimate.identify_estimate(self.duration), self.allow_large)
        if self.passes < 1:
            raise UsageError(f"--passes must be at least 1, got {self.passes}")
        if not 0 < self.amplitude <= 1.5:
            raise UsageError(f"--amplitude must be in (0, 1.5] rad (the range of motion), got {self.amplitude}")
        self._check_rig_knobs()

    def _check_rig_knobs(self) -> None:
        check_knobs(self)  # every sweepable field against its own range (scenarios.sweep.knobs)
        if self.duration < MIN_SAMPLES / self.rate_hz:  # at the dataset's own rate (checked just above)
            raise UsageError(f"--duration {self.duration} s gives fewer than {MIN_SAMPLES} samples at "
                             f"{self.rate_hz:g} Hz, the fewest the classifier accepts; use at least "
                             f"{MIN_SAMPLES / self.rate_hz:g} s")
        if self.plant == "rig" and (self.inertia_scale, self.mgr_scale) != (1.0, 1.0):
            raise UsageError("inertia_scale and mgr_scale scale plant 'ode' only; the rig's load comes from "
                             "its model file (--model)")


@dataclass(frozen=True)
class IdentifyResult:
    """One identification run: the 1 kHz trajectory, the 20 Hz samples, the hand's
    schedule (None without pushes), the dataset of the file contract and the plant's
    values (SI units)."""

    config: IdentifyConfig
    traj: Trajectory = field(repr=False)
    samples: IdentificationSamples = field(repr=False)
    hand: HandPerturbation | None
    dataset: Dataset = field(repr=False)
    plant: dict
    torque_loop: dict
    payloads: PayloadSchedule | None = None


def _rig(config: IdentifyConfig) -> Rig:
    """The rig with the config's sensors, friction and torque loop (the reference rig by default)."""
    rig = testbed.Rig(config.model)
    c = config
    sensors = SensorModel(encoder_bits=c.encoder_bits, tau_noise=c.torque_noise,
                          velocity_cutoff_hz=SensorModel.velocity_cutoff_hz / c.velocity_filter_scale)
    scales = (c.friction_scale, c.coulomb_scale, c.load_friction_scale, c.stribeck_scale, c.stribeck_speed_scale,
              c.viscous_scale, c.torque_kp_scale, c.torque_kd_scale)
    if scales == (1.0,) * len(scales) and sensors == rig.config.sensors:
        return rig
    f, g = rig.config.friction, rig.config.torque_loop
    friction = replace(f, c0=f.c0 * c.friction_scale * c.coulomb_scale,
                       c1=f.c1 * c.friction_scale * c.load_friction_scale,
                       static_ratio=1.0 + (f.static_ratio - 1.0) * c.stribeck_scale,
                       v_stribeck=f.v_stribeck * c.stribeck_speed_scale)
    loop = testbed.TorqueLoopGains(Kp=g.Kp * c.torque_kp_scale, Kd=g.Kd * c.torque_kd_scale,
                           derivative_cutoff_hz=g.derivative_cutoff_hz)
    rig = testbed.Rig(c.model, testbed.RigConfig(friction=friction, sensors=sensors, torque_loop=loop))
    rig.model.dof_damping[rig.ids.load_dof] *= c.friction_scale * c.viscous_scale  # viscous part, a model value
    return rig


def run_identify(config: IdentifyConfig, progress=None) -> IdentifyResult:
    """Run the identification protocol (no files written)."""
    from .protocols.ode_plant import simulate_ode

    if config.plant == "ode":
        return IdentifyResult(config, *simulate_ode(config, _family_meta(config), AMPLITUDE))
    rig = _rig(config)
    ref = testbed.ExplorationReference(amplitude=config.amplitude, period=config.duration / config.passes)
    pd = controllers.PDPositionController(PD_KP, PD_KD, ref, ref.velocity, tau_max=rig.tau_max)
    rng = np.random.default_rng(config.seed)
    duty = config.push_duty
    hand = testbed.HandPerturbation.random(config.duration, rng, amplitude=tuple(config.push_amplitude),
                                   release_share=config.release_share, shape=config.push_shape,
                                   fraction=(duty - 0.05, duty + 0.05)) if config.perturb else None
    noise_seed = int(rng.integers(2**31))
    schedule = _payload_schedule(config, rig) if config.payloads is not None else None
    traj = testbed.run(rig, pd, config.duration, seed=noise_seed, hand=hand, payloads=schedule, progress=progress)
    logged = traj if config.torque_bias == 0 else replace(traj, tau_meas=traj.tau_meas + config.torque_bias)
    samples = testbed.downsample(logged, rate_hz=config.rate_hz, thresholds=testbed.LabelThresholds(), payloads=schedule is not None,
                         filter_window=FILTER_WINDOW * config.velocity_filter_scale)
    plant = dict(mgr_Nm=rig.mgr, k_spring_Nm_per_rad=rig.k_spring, load_inertia_kgm2=rig.load_inertia,
                 contact_radius_m=rig.contact_radius)
    meta = dict(samples.meta, source="sea-testbed identify", seed=config.seed, duration_s=config.duration,
                passes=config.passes, amplitude_rad=config.amplitude, perturbed=config.perturb,
                model=str(config.model) if config.model else "models/scene.xml", plant=plant,
                rig=_family_meta(config))
    if schedule is not None:
        meta.update(payload_masses_kg=list(schedule.masses), payload_switch_times_s=list(schedule.times),
                    payload_modes=[schedule.initial, *schedule.modes],
                    payload_mgr_Nm=[rig.payloads.mgr(k) for k in range(len(schedule.masses))],
                    payload_inertia_kgm2=[rig.payloads.inertia(k) for k in range(len(schedule.masses))])
    return IdentifyResult(config, traj, samples, hand, Dataset(meta=meta, **samples.arrays()), plant,
                          dict(Kp=rig.config.torque_loop.Kp, Kd=rig.config.torque_loop.Kd), schedule)


def _family_meta(config: IdentifyConfig) -> dict:
    """The run's plant-family knobs (dataset meta ``rig``)."""
    return dict(push_amplitude_Nm=list(config.push_amplitude), release_share=config.release_share,
                torque_noise_Nm=config.torque_noise, encoder_bits=config.encoder_bits,
                friction_scale=config.friction_scale, plant=config.plant, torque_bias_Nm=config.torque_bias,
                push_shape=config.push_shape, push_duty=config.push_duty,
                **{k: getattr(config, k) for k in FAMILY_SCALES})


def _payload_schedule(config: IdentifyConfig, rig: Rig) -> PayloadSchedule:
    """The seeded payload changes of the run (their own stream: the hand's draws stay)."""
    check_masses(config.payloads, rig.payloads.slots)
    switches = config.switches if config.switches is not None else max(1, int(config.duration // PAYLOAD_SWITCH_EVERY))
    rng = np.random.default_rng([config.seed, 8])
    try:
        # every stretch, the first and the last included, lasts at least the dwell
        dwell = min(PAYLOAD_MIN_DWELL, config.duration / (switches + 2))
        return testbed.PayloadSchedule.random(config.payloads, switches, config.duration, rng, min_dwell=dwell,
                                      margin=dwell)
    except PayloadError as exc:
        raise UsageError(f"--switches: {exc}") from None


main = scenario_main(NAME)


if __name__ == "__main__":
    sys.exit(main())
