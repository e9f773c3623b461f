"""PerJointGP, the arm's per-joint baseline (issue 21 item 3a); its loop work against Stokes
is in test_gradient_field.py (a planted curl's 2 k pi r^2 is learned, the gradient field's 0)."""
import numpy as np
import pytest

from learning import GaussianProcess, PerJointGP


def _data(n=80, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (n, 2))
    tau = np.stack([0.5 * np.sin(q[:, 0]) + 0.2 * np.sin(q.sum(1)), 0.2 * np.sin(q.sum(1))], 1)
    return q, tau + 0.002 * rng.standard_normal(tau.shape)


def test_each_joint_is_its_own_gp_on_the_whole_pose():
    q, tau = _data()
    model = PerJointGP().fit(q, tau)
    x = _data(20, seed=1)[0]
    alone = np.stack([GaussianProcess().fit(q, tau[:, a]).predict(x) for a in range(2)], axis=1)
    np.testing.assert_array_equal(model.predict(x), alone)
    assert model.n_joints_ == 2 and len(model.models_) == 2


def test_it_recovers_a_planted_two_joint_gravity_field():
    q, tau = _data(150)
    x = _data(50, seed=2)[0]
    truth = np.stack([0.5 * np.sin(x[:, 0]) + 0.2 * np.sin(x.sum(1)), 0.2 * np.sin(x.sum(1))], 1)
    assert np.sqrt(np.mean((PerJointGP().fit(q, tau).predict(x) - truth) ** 2)) < 0.01  # N m, noise 0.002


@pytest.mark.parametrize("q, tau", [(np.zeros((5, 2)), np.zeros((5, 3))), (np.zeros(5), np.zeros(5))])
def test_bad_input_is_refused_in_one_line(q, tau):
    with pytest.raises(ValueError, match="one shape"):
        PerJointGP().fit(q, tau)


def test_an_unfitted_model_and_a_wrong_pose_say_how_to_fix():
    with pytest.raises(RuntimeError, match="call fit"):
        PerJointGP().predict(np.zeros((1, 2)))
    q, tau = _data(30)
    with pytest.raises(ValueError, match="2 joint angles"):
        PerJointGP().fit(q, tau).predict(np.zeros((1, 3)))
