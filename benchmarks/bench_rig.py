"""Closed-loop step rate of the full rig loop against a bare mj_step loop, for the
actuator (n = 1) and the two-joint arm (n = 2) (issues: testbed, 21).

Run on demand: ``.venv/bin/python benchmarks/bench_rig.py``.  On each model the loops
run in the same process, interleaved, several times; medians, ranges and the ratios to
bare mj_step on the same model are printed (this machine is shared and noisy, so only
the ratios are meaningful).  Loops, per model:
  bare       mj_step, replaying the motor commands of a rig run (the same motion: a
             model left alone comes to rest and sleeps, which would flatter mj_step);
  minimal    bare plus the least a closed loop in Python does per step: read the
             joint angles and rates and call a controller (it returns the command);
  + PD       bare plus identify's own controller (below) on the true state, nothing
             else: no sensors, torque loop, friction law, hand or log.  If this is
             under 0.8x, no work on the rig's side can reach 0.8x with a controller
             written in Python;
  + sensing  bare plus what a MuJoCo actuator or sensor cannot own, because it acts on
             measured signals: per joint the quantised encoders, the spring torque from
             their difference plus noise, the velocity filter, then identify's controller
             and the torque loop on the measured spring torque (no friction law, hand,
             log row or checks).  Under 0.8x here means 0.8x needs these in compiled code;
  + friction as + sensing, with the rig's physics step: the load's friction law (Coulomb
             growing with the gravity load, Stribeck; MuJoCo's frictionloss is a constant
             per step, so the level is set each step) and the contact torque read;
  rig, zero  testbed.run with that zero controller (sensors, friction law, torque
             loops, logging, no hand);
  rig        testbed.run with what identify runs: a PD on a reference and the hand
             (actuator: PDPositionController + HandPerturbation; arm: the joint PD of
             scenarios.protocols.arm_identify + TipHand).
"""
from __future__ import annotations

import math
import statistics
import time

import mujoco
import numpy as np

from controllers import PDPositionController
from scenarios.protocols.arm_identify import PD_KD, PD_KP, _JointPD
from testbed import ARM2_MODEL_PATH, ExplorationReference, HandPerturbation, PathReference, Rig, TipHand, run
from testbed.environment import environment
from testbed.loop import _plant, _ports
from testbed.sensors import lowpass_coefficient
from testbed.torque_loop import TorqueLoop

STEPS = 10_000
REPEATS = 11


def _commands(rig: Rig) -> list:
    """The motor commands (N m, per step, per joint) of one rig run with the PD and the
    hand: the bare loops replay them, so that MuJoCo integrates the same motion (a model
    left alone comes to rest and its trees fall asleep, which would flatter mj_step)."""
    if not hasattr(rig, "_bench_u"):
        controller, hand = _pd_and_hand(rig)
        rig._bench_u = np.asarray(run(rig, controller, STEPS * rig.dt, hand=hand).u).reshape(STEPS, rig.n).tolist()
    return rig._bench_u


def bare_rate(rig: Rig) -> float:
    """mj_step with the recorded commands written to ctrl: MuJoCo's share."""
    m, d, u = rig.model, rig.data, _commands(rig)
    act, ctrl, step = [j.motor_actuator for j in rig.joints], d.ctrl, mujoco.mj_step
    rig.reset(0.0)
    t0 = time.perf_counter()
    for i in range(STEPS):
        for a, x in zip(act, u[i]):
            ctrl[a] = x
        step(m, d)
    return STEPS / (time.perf_counter() - t0)


def minimal_rate(rig: Rig) -> float:
    """As bare, plus the least a closed loop in Python adds: read q and q_dot, call a
    controller (it returns the recorded command)."""
    m, d, u = rig.model, rig.data, _commands(rig)
    qa, va, act = [j.load_qpos for j in rig.joints], [j.load_dof for j in rig.joints], [j.motor_actuator
                                                                                       for j in rig.joints]
    item_q, item_v, ctrl, step = d.qpos.item, d.qvel.item, d.ctrl, mujoco.mj_step

    def controller(i, q, v):
        return u[i]
    rig.reset(0.0)
    t0 = time.perf_counter()
    for i in range(STEPS):
        for a, x in zip(act, controller(i, [item_q(a) for a in qa], [item_v(a) for a in va])):
            ctrl[a] = x
        step(m, d)
    return STEPS / (time.perf_counter() - t0)


def controller_rate(rig: Rig) -> float:
    """As bare, with identify's controller (the PD on its reference) computing the command
    from the true state each step: the controller's own cost, without the rig."""
    controller, _ = _pd_and_hand(rig)
    m, d, dt = rig.model, rig.data, rig.dt
    qa, va, act = [j.load_qpos for j in rig.joints], [j.load_dof for j in rig.joints], [j.motor_actuator
                                                                                       for j in rig.joints]
    item_q, item_v, ctrl, step = d.qpos.item, d.qvel.item, d.ctrl, mujoco.mj_step
    rig.reset(0.0)
    t0 = time.perf_counter()
    if rig.n == 1:
        (a,), (b,), (c,) = qa, va, act
        for i in range(STEPS):
            ctrl[c] = controller(i * dt, item_q(a), item_v(b))
            step(m, d)
    else:
        array = np.array
        for i in range(STEPS):
            u = controller(i * dt, array([item_q(a) for a in qa]), array([item_v(b) for b in va]))
            for c, x in zip(act, u):
                ctrl[c] = x
            step(m, d)
    return STEPS / (time.perf_counter() - t0)


def sensing_rate(rig: Rig, friction: bool = False) -> float:
    """As bare, with the loop's own sensing, controller and torque loops (testbed.loop's
    per-step arithmetic, copied) and nothing else of the rig; with ``friction`` the physics
    step is the rig's own (``testbed.loop._plant``: the load's friction law set per step,
    mj_step, the contact torque read), without hand or probe."""
    controller, _ = _pd_and_hand(rig)
    m, d, dt, cfg = rig.model, rig.data, rig.dt, rig.config
    qa, qm, act = [j.load_qpos for j in rig.joints], [j.motor_qpos for j in rig.joints], [j.motor_actuator
                                                                                          for j in rig.joints]
    k_s, J, floor = rig.k_springs, range(rig.n), math.floor
    count, per_count, rate = cfg.sensors.encoder_step, 1.0 / cfg.sensors.encoder_step, 1.0 / dt
    gain = lowpass_coefficient(cfg.sensors.velocity_cutoff_hz, dt)
    loops = [TorqueLoop(cfg.torque_loop, dt, tau_max) for tau_max in rig.tau_maxes]
    noise = (np.random.default_rng(0).standard_normal(STEPS * rig.n) * cfg.sensors.tau_noise).tolist()
    item_q, ctrl, step = d.qpos.item, d.ctrl, mujoco.mj_step
    pack, unpack = _ports(rig.n)  # the loop's own: a float for n = 1, arrays of n for n > 1
    rig.reset(0.0)
    plant = (_plant(rig, None, 1, environment(rig, STEPS, 1, None, (), None, None, None).friction_moments, None)
             if friction else None)
    prev = [floor(item_q(a) * per_count + 0.5) * count for a in qa]
    meas, tau_meas, vel = [0.0] * rig.n, [0.0] * rig.n, [0.0] * rig.n
    t0 = time.perf_counter()
    for i in range(STEPS):
        for j in J:
            meas[j] = x = floor(item_q(qa[j]) * per_count + 0.5) * count
            tau_meas[j] = k_s[j] * (floor(item_q(qm[j]) * per_count + 0.5) * count - x) + noise[i * rig.n + j]
            vel[j] += gain * ((x - prev[j]) * rate - vel[j])
            prev[j] = x
        tau_des = unpack(controller(i * dt, pack(meas), pack(vel)))
        for j in J:
            ctrl[act[j]] = loops[j](tau_des[j], tau_meas[j])
        if plant is None:
            step(m, d)
        else:
            plant(i, i, meas, vel)
    return STEPS / (time.perf_counter() - t0)


def zero_rate(rig: Rig) -> float:
    zero = 0.0 if rig.n == 1 else np.zeros(rig.n)
    t0 = time.perf_counter()
    run(rig, lambda t, q, v: zero, STEPS * rig.dt)
    return STEPS / (time.perf_counter() - t0)


def _pd_and_hand(rig: Rig) -> tuple:
    rng = np.random.default_rng(0)
    if rig.n == 1:
        ref = ExplorationReference(1.3, 8.0)
        return PDPositionController(20.0, 0.5, ref, ref.velocity), HandPerturbation.random(STEPS * rig.dt, rng)
    return _JointPD(PD_KP, PD_KD, PathReference.covering(rig.n), rig.tau_max), TipHand.random(STEPS * rig.dt, rng)


def rig_rate(rig: Rig) -> float:
    controller, hand = _pd_and_hand(rig)
    t0 = time.perf_counter()
    run(rig, controller, STEPS * rig.dt, hand=hand)
    return STEPS / (time.perf_counter() - t0)


LOOPS = (("bare mj_step", bare_rate), ("minimal Python loop", minimal_rate), ("bare + PD controller", controller_rate),
         ("bare + sensing, PD, torque loop", sensing_rate),
         ("... + the friction law", lambda rig: sensing_rate(rig, friction=True)),
         ("rig, zero controller", zero_rate), ("rig (PD + hand)", rig_rate))


def measure(rig: Rig) -> dict[str, list[float]]:
    rates = {name: [] for name, _ in LOOPS}
    for _ in range(REPEATS):
        for name, rate in LOOPS:
            rates[name].append(rate(rig))
    return rates


def main() -> None:
    print(f"{STEPS} steps x {REPEATS} interleaved repeats; steps/s median [min, max], ratio of medians to bare")
    for label, path in (("actuator (n = 1)", None), ("arm2 (n = 2)", ARM2_MODEL_PATH)):
        rates = measure(Rig(path))
        bare = statistics.median(rates["bare mj_step"])
        print(label)
        for name, values in rates.items():
            med = statistics.median(values)
            print(f"  {name:<24}{med:>10,.0f}  [{min(values):>8,.0f}, {max(values):>8,.0f}]  ratio {med / bare:.2f}"
                  f"  ({1e6 / med:.1f} us/step)")
    print("target (issue 21): rig / bare >= 0.8 on both models")


if __name__ == "__main__":
    main()
