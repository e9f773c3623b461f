"""Passivity on the two-joint MuJoCo arm (issue 21, "Passivity on the arm"; docs/arm.md section 12).

One fixture runs scenarios.protocols.arm_passivity's protocol (tip strikes, the wall, two ring-downs)
with each feedforward: none and the learned gradient field must pass on every run, the
planted curl must be caught, the curl inside VectorEnergyTank (and VectorCreditTank, with
the dissipation credit) must pass on every run, and the tank's old relay scale must fail
on the wall (docs/arm.md section 12); the port energy in joint space, tau_ext . theta_dot, must be the
tip's f . x_dot with f the strikes' own world force (J' f . theta_dot = f . J theta_dot).

Tuned on: seed 0 (scenarios.protocols.tuning.ARM_PASSIVITY_SEEDS: CURL_K and the protocol were set on
it); the held-out seed 1 is reported once in docs/arm.md section 12.  The gradient field
is fitted on a 16 s identification run (the scenario's 33 s, halved for the test's time).
"""
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from controllers import joint_step_power, step_energy, tip_step_power
from scenarios.protocols.arm_passivity import (CURL_K, SET_POSE, TANK_CAPACITY, TOL, WALL_MODEL, WALL_RUN, WALL_START,
                                               ArmPassivityConfig, CurlFeedforward, simulate_arm_passivity,
                                               run_arm_passivity)
from scenarios.protocols.arm_rendering import arm_chain, identification_samples, learned_potential
from testbed import ARM2_MODEL_PATH, Rig, chain_storage
from tests.controllers.test_vector_tank import _Relay

SEED = 0


@pytest.fixture(scope="module")
def fitted():
    with threadpool_limits(1):
        return learned_potential(identification_samples(SEED, 16.0, Rig(ARM2_MODEL_PATH)))


@pytest.fixture(scope="module")
def result(fitted):
    with threadpool_limits(1):
        return run_arm_passivity(ArmPassivityConfig(seed=SEED, identification_s=16.0), learned=fitted)


def _saturated_after_impact(run):
    """Steps with a motor at its 5 N m limit after the first 0.3 s."""
    return int(np.sum(np.any(np.abs(run.traj.u[run.traj.t > 0.3]) >= 0.999 * 5.0, axis=1)))


def test_none_and_the_learned_gradient_field_are_passive_on_every_run(result):
    for name in ("none", "gradient-field"):
        assert result.passive[name], [r.verdict for r in result.runs[name]]
        for r in result.runs[name]:
            assert r.verdict.max_violation < 0.1 * TOL
            assert not r.traj.meta["warnings"]
    # the wall and the strikes are contacts: energy crossed the port
    wall = result.runs["none"][1]
    assert wall.kind == "wall" and np.abs(wall.traj.tau_ext).max() > 5.0
    assert result.runs["none"][0].energy.max() > 0.02  # J the strikes put in




def test_the_planted_curl_is_active_where_the_gradient_field_passes(result):
    assert not result.passive["curl"]
    by_kind = {r.kind: r for r in result.runs["curl"]}
    assert by_kind["wall"].verdict.max_violation > 10 * TOL  # J: the curl's work on the way into the wall
    grad = {r.kind: r for r in result.runs["gradient-field"]}
    assert by_kind["ring-down 1"].verdict.max_violation > 10 * max(grad["ring-down 1"].verdict.max_violation, 1e-4)


@pytest.mark.parametrize("tank", ["curl+tank", "curl+credit"])
def test_the_tank_makes_the_curl_passive_on_every_run(result, tank):
    for run in result.runs[tank]:
        assert run.verdict.passive, (run.kind, run.verdict)
        assert run.tank.tank.min() >= -TOL
    assert result.passive[tank]
    # against the wall the scale fades with the level: the motors stay off their limits
    wall = {r.kind: r for r in result.runs[tank]}["wall"]
    assert _saturated_after_impact(wall) == _saturated_after_impact(result.runs["gradient-field"][1]) == 0


def test_the_old_relay_scale_is_caught_on_the_wall(fitted):
    """The tank before the fade and the horizon (a = 1 whenever the curl pays back, each step's
    own work): against the board its scale switches at the control rate, the motors saturate
    and the torque loop's tracking error does the work the tank refused (0.19 J at 33 s)."""
    rig = Rig(ARM2_MODEL_PATH.parent / WALL_MODEL)
    relay = _Relay(fitted, CurlFeedforward(fitted, CURL_K, SET_POSE).curl, dt=rig.dt, capacity=TANK_CAPACITY)
    with threadpool_limits(1):
        run = simulate_arm_passivity(rig, relay, "wall", seed=SEED, duration=WALL_RUN, theta_init=WALL_START)
    assert run.verdict.max_violation > 10 * TOL
    assert _saturated_after_impact(run) > 100
    assert run.loop_work_worst >= run.verdict.max_violation - TOL  # the loop's work, not the tank's booking


def test_the_credit_pays_the_curl_out_of_what_the_arm_dissipated(result):
    """ring-down 2: the plain tank's 0.05 J is spent at once (mean scale 0.009 measured), the
    credited tank refills from the damping and friction the ring-down dissipates."""
    plain = {r.kind: r for r in result.runs["curl+tank"]}["ring-down 2"].tank.scale.mean()
    credited = {r.kind: r for r in result.runs["curl+credit"]}["ring-down 2"].tank.scale.mean()
    assert credited > 0.5 > 0.1 > plain


def test_joint_and_tip_port_energies_agree_and_a_wrong_jacobian_does_not(result):
    strikes = result.runs["none"][0]
    assert strikes.kind == "strikes"
    scale = np.abs(strikes.energy).max()
    right = np.abs(strikes.energy - strikes.energy_tip).max()
    assert right < 0.02 * scale
    tr = strikes.traj
    chain = arm_chain(Rig(ARM2_MODEL_PATH))
    for wrong_J in (lambda q: chain.jacobian(q).T, lambda q: chain.jacobian(q)[::-1]):  # J', rows swapped
        x_dot = np.einsum("nij,nj->ni", np.array([wrong_J(q) for q in tr.theta]), tr.theta_dot)
        E_wrong = step_energy(tr.t, tip_step_power(tr.f_hand[:, [0, 2]], x_dot))
        assert np.abs(strikes.energy - E_wrong).max() > 10 * right
    # and the joint-space form is the sum over joints
    assert np.allclose(strikes.energy, step_energy(tr.t, joint_step_power(tr.tau_ext, tr.theta_dot)), atol=0)


def test_the_links_storage_is_the_rigs_inertia_and_the_chain_gravity():
    rig = Rig(ARM2_MODEL_PATH)
    v = np.array([[0.7, -1.3]])
    assert chain_storage(rig, [[0.0, 0.0]], v)[0] == pytest.approx(0.5 * v[0] @ rig.load_inertia @ v[0], rel=1e-12)
    q = np.array([[0.4, -0.9]])
    G1, G2 = rig.link_moments
    assert chain_storage(rig, q, [[0.0, 0.0]])[0] == pytest.approx(G1 * (1 - np.cos(0.4)) + G2 * (1 - np.cos(-0.5)),
                                                                   rel=1e-12)
    with pytest.raises(ValueError, match="samples, 2"):
        chain_storage(rig, [[0.0]], [[0.0]])
