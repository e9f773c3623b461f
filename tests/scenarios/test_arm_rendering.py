"""Rendering at the tip of the two-joint arm (issue 21, "Rendering at the tip"; docs/arm.md section 9).

The issue's two checks on the MuJoCo arm, with a probe at the tip (testbed.TipProbe):

* zero impedance: the learned gradient field's RMS interaction force is below that of the
  analytic chain gravity with every mass 10 % off, both ways (x1.1 and x0.9);
* Cartesian stiffness: a full 2 x 2 K (150 and 60 N/m, stiff axis at 30 degrees) rendered
  with the learned feedforward and fitted from the probe is within 5 % in eigenvalues and
  3 degrees in orientation.

Planted (each could fail): a gradient field learned from torques 10 % too large (the data
of an arm 10 % heavier) loses to the one learned from the arm; a K rotated to -45 degrees
is recovered at -45, not at 30; a K the springs cannot render is refused.

Tuned on: identification seed 0 and sensor seed 0 (the line, the pose, the gains and
speeds of arm_rendering were chosen on them); the held-out seed and matrix are reported
once in docs/arm.md section 9, not asserted here.
"""
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from controllers import PotentialFeedforward, angle_difference
from learning import GradientFieldGP
from scenarios.protocols.arm_rendering import (ArmStiffnessConfig, ArmZeroConfig, identification_samples,
                                               learned_potential, run_arm_stiffness, run_arm_zero_impedance)
from testbed import ARM2_MODEL_PATH, Rig

SEED = 0  # the tuning seed (docs/arm.md section 9)


@pytest.fixture(scope="module")
def rig():
    return Rig(ARM2_MODEL_PATH)


@pytest.fixture(scope="module")
def samples(rig):
    return identification_samples(SEED, rig=rig)


@pytest.fixture(scope="module")
def learned(samples):
    with threadpool_limits(1):
        return learned_potential(samples)


@pytest.fixture(scope="module")
def zero(rig, learned):
    with threadpool_limits(1):
        return run_arm_zero_impedance(ArmZeroConfig(seed=SEED, feedforwards=("analytic+10%", "analytic-10%",
                                                                              "gradient-field")), learned, rig)


def test_zero_impedance_learned_beats_a_10_percent_mass_error(zero):
    rms = zero.rms_force
    assert rms["gradient-field"] < rms["analytic+10%"]
    assert rms["gradient-field"] < rms["analytic-10%"]
    assert all(not r[0].meta["warnings"] for r in zero.runs.values())


def test_planted_gradient_field_with_a_10_percent_error_loses(rig, samples, zero):
    with threadpool_limits(1):
        heavy = PotentialFeedforward(GradientFieldGP().fit(samples.theta, 1.1 * samples.tau))
        planted = run_arm_zero_impedance(ArmZeroConfig(seed=SEED, feedforwards=("gradient-field",)), heavy, rig)
    assert planted.rms_force["gradient-field"] > zero.rms_force["gradient-field"]


def _check_rendered(result, angle):
    assert abs(result.K_commanded[0, 1]) > 10.0  # a full matrix, not only diagonal (N/m)
    assert np.max(np.abs(result.eigenvalue_errors)) < 0.05
    assert abs(result.angle_error) < 3.0
    assert abs(angle_difference(result.fit.angle, angle)) < 3.0


def test_cartesian_stiffness_rendered_within_5_percent_and_3_degrees(rig, learned):
    with threadpool_limits(1):
        result = run_arm_stiffness(ArmStiffnessConfig(seed=SEED), learned, rig)
    _check_rendered(result, 30.0)


def test_planted_rotation_is_rendered_at_its_angle(rig, learned):
    with threadpool_limits(1):
        result = run_arm_stiffness(ArmStiffnessConfig(seed=SEED, angle=-45.0), learned, rig)
    _check_rendered(result, -45.0)
    assert abs(angle_difference(result.fit.angle, 30.0)) > 60.0


def test_a_stiffness_the_springs_cannot_render_is_refused(rig):
    with pytest.raises(ValueError, match="lower K"):
        run_arm_stiffness(ArmStiffnessConfig(eigenvalues=(400.0, 60.0)), None, rig)


def test_inverse_kinematics_puts_the_tip_there(rig):
    from scenarios.protocols.arm_rendering import arm_chain, inverse_kinematics

    chain = arm_chain(rig)
    assert chain.offsets == ((0.0, -0.2), (0.0, -0.15))  # models/arm2.xml
    for q in ([0.6, -1.0], [0.3, -0.8], [-0.4, -1.3]):
        x = chain.tip(np.array(q))
        np.testing.assert_allclose(inverse_kinematics(chain, x), q, atol=1e-12)
        assert inverse_kinematics(chain, x, elbow=1.0)[1] == pytest.approx(-q[1])
    with pytest.raises(ValueError, match="reach"):
        inverse_kinematics(chain, (0.0, -0.36))
