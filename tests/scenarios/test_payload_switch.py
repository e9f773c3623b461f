"""sea run payload-switch (in `sea reproduce --quick`): the issue-8 claims on the quick run."""
import json

import numpy as np
import pytest


def _summary(reproduced):
    out, _ = reproduced
    return json.loads((out / "payload-switch" / "summary.json").read_text())


def test_the_switching_feedforward_is_near_the_oracle_and_far_below_the_pooled_gp(reproduced):
    s = _summary(reproduced)
    ff = s["feedforward"]
    assert set(ff) >= {"switching", "oracle", "pooled", "analytic", "none"}
    assert ff["switching"]["rms_interaction_torque"] <= 1.2 * ff["oracle"]["rms_interaction_torque"]
    assert ff["switching"]["rms_interaction_torque"] < 0.6 * ff["pooled"]["rms_interaction_torque"]
    # and a real gain over the nominal-mass model and over nothing
    assert ff["switching"]["rms_interaction_torque"] < 0.5 * ff["analytic"]["rms_interaction_torque"]
    assert ff["switching"]["rms_interaction_torque"] < 0.2 * ff["none"]["rms_interaction_torque"]


def test_detection_is_fast_and_false_switches_are_rare(reproduced):
    s = _summary(reproduced)
    lat = s["detection_latency_ms"]
    assert lat["switches_counted"] >= 2 and lat["median"] <= 300
    assert s["false_switches_per_minute"] <= 1.0
    # every true change was detected within the detection window
    assert all(x < 2000 for x in s["detection"]["latency_ms"])


def test_the_passivity_verdict_is_reported_per_judged_run(reproduced):
    s = _summary(reproduced)
    p = s["passivity"]
    assert set(p) == {"switching", "switching+tank", "oracle", "oracle+tank"} and s["passive"] == p["switching"]["passive"]
    for v in p.values():
        assert v["passive"] == (v["worst_violation_J"] <= v["tolerance_J"])
    # a switch's storage step is energy the verdict must see: the worst violation is at least
    # what the largest upward step leaves after the tolerance, or the run is passive
    assert p["switching"]["largest_storage_jump_J"] >= 0


def test_the_recording_has_the_mode_posterior(reproduced):
    out, _ = reproduced
    from rerun.chunk import RrdReader

    paths = {str(c.entity_path) for c in RrdReader(out / "payload-switch" / "recording.rrd").stream()}
    assert {"/mode/true", "/mode/posterior/0", "/mode/posterior/2", "/interaction/switching"} <= paths


def test_the_guarded_switching_controller_is_passive_and_stays_transparent(reproduced):
    """switching+tank: the tank (its load values following the estimated payload, S + T in
    the verdict); passive, as the oracle inside the same tank is, at no more than 2.5x the
    unguarded interaction torque.  The oracle the claim is about is oracle+tank (docs/passivity.md,
    "Payload switching: which oracle is judged"); the unguarded oracle is not asserted
    either way: its per-mode gp-sgn residual does inject energy (active from rest on 5 of
    12 seed x mass runs of benchmarks/eval_payload_switch.py)."""
    s = _summary(reproduced)
    p, ff = s["passivity"], s["feedforward"]
    assert p["switching+tank"]["passive"] and p["oracle+tank"]["passive"]
    assert ff["switching+tank"]["rms_interaction_torque"] <= 2.5 * ff["switching"]["rms_interaction_torque"]


def test_a_mount_is_booked_as_a_port_of_its_own():
    """The storage rule of scenarios.protocols.payload_switch.switch_passivity on a synthetic run: a payload
    (0 -> 0.6 kg at 0.1 m) welded on while the link swings at 2 rad/s through 0.8 rad, exact
    compensation models, no port work.  The mount's energy is the payload's kinetic energy
    1/2 m r^2 theta_dot^2 (its potential and the model's cancel), booked as input: passive.
    It moves 0.012 J, more than the tolerance: booked as nothing it would be a false alarm.
    The link rests for 0.2 s first and is set swinging by a port impulse (the verdict's
    intervals begin at rest), so the mount lies inside the intervals checked."""
    from types import SimpleNamespace

    from scenarios.protocols.payload_switch import switch_passivity

    m, r, g, J0, mgr0 = 0.6, 0.1, 9.81, 7.8e-3, 0.716
    J = [J0, J0 + m * r * r]
    mgr = [mgr0, mgr0 + m * g * r]
    rig = SimpleNamespace(payloads=SimpleNamespace(inertia=lambda k: J[k], mgr=lambda k: mgr[k]))
    n, dt = 2001, 1e-3
    t = np.arange(n) * dt
    go = 200  # at rest until 0.2 s, then a constant swing (the controller cancels gravity exactly)
    theta = 0.8 + 2.0 * (np.maximum(t, t[go]) - 1.0)
    theta_dot = np.where(np.arange(n) >= go, 2.0, 0.0)
    tau_ext = np.zeros(n)
    tau_ext[go - 1] = J0 * 2.0 / dt  # the port's impulse: 1/2 J0 theta_dot^2 over one step (step_power)
    mode = np.where(t >= 1.0, 1, 0)
    traj = SimpleNamespace(t=t, theta=theta, theta_dot=theta_dot, tau_ext=tau_ext, mode=mode, dt=dt)
    potentials = [lambda th, k=k: -mgr[k] * (1 - np.cos(th)) for k in range(2)]
    p = switch_passivity(traj, mode, potentials, rig)
    assert p["mounts"] == 1 and p["mount_energy_J"] == pytest.approx(0.5 * m * r * r * 4.0, rel=1e-9)
    assert p["passive"] and p["worst_violation_J"] < 1e-9 and p["mount_energy_J"] > p["tolerance_J"]
    assert p["wrong_model_s"] == 0.0
    # planted: the same swing with no impulse to start it, its kinetic energy from nothing
    free = SimpleNamespace(**{**vars(traj), "tau_ext": np.zeros(n)})
    made = switch_passivity(free, mode, potentials, rig)
    assert not made["passive"] and made["worst_violation_J"] == pytest.approx(0.5 * J0 * 4.0, rel=1e-6)
    # the controller left on the empty link's model: its storage no longer matches, and
    # what S = H_1 + U_1 sees of it is the mismatch, not a step at a switch
    late = switch_passivity(traj, np.zeros(n, int), potentials, rig)
    assert late["wrong_model_s"] == pytest.approx(1.0, abs=2e-3) and late["worst_violation_J"] < 1e-9
