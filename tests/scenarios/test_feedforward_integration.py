"""The learned feedforwards built from real classify output (paper Section VI)."""
import numpy as np
import pytest

from learning import load_model
from scenarios.protocols.impedance import DESIGN_MGR, make_feedforward_for


@pytest.fixture(scope="module")
def models(reproduced):
    out, _ = reproduced
    return {"gp": (load_model(out / "classify" / "model.npz"), None),
            "gp-sgn": (load_model(out / "classify" / "model_sgn.npz"), None)}


def test_erf_potential_derivative_is_minus_the_gp_feedforward(models):
    """docs/design.md section 4: dU/dtheta = -tau_ff for the learned, position-only GP."""
    ff = make_feedforward_for("gp", models)
    th = np.linspace(-1.4, 1.4, 57)
    h = 1e-5
    dU = (ff.potential(th + h) - ff.potential(th - h)) / (2 * h)
    tau = np.array([ff(float(t), 0.0) for t in th])
    assert np.max(np.abs(dU + tau)) < 1e-6
    assert ff.potential(np.array([0.0]))[0] == pytest.approx(0.0, abs=1e-12)


def test_gp_feedforward_is_the_gp_mean_on_its_branches(models):
    gp = models["gp"][0]
    ff = make_feedforward_for("gp", models)
    v = gp.branch_speed()
    th = np.linspace(-1.2, 1.2, 25)
    z = np.zeros_like(th)
    mean = 0.5 * (gp.predict(np.c_[th, z + v, z]) + gp.predict(np.c_[th, z - v, z]))
    got = np.array([ff(float(t), 0.7) for t in th])  # position only: the velocity is ignored
    assert np.max(np.abs(got - mean)) < 1e-8


def test_gp_feedforward_approximates_gravity(models):
    """What the position-only model should learn: m g r sin(theta) (friction averages out)."""
    ff = make_feedforward_for("gp", models)
    th = np.linspace(-1.2, 1.2, 25)
    tau = np.array([ff(float(t), 0.0) for t in th])
    assert np.sqrt(np.mean((tau - DESIGN_MGR * np.sin(th)) ** 2)) < 0.1


def test_gp_sgn_feedforward_learns_the_coulomb_band(models):
    """Moving up minus moving down = twice the load friction f_c(theta) = 0.05 + 0.15 |m g r sin|."""
    ff = make_feedforward_for("gp-sgn", models)
    th = np.linspace(-1.0, 1.0, 21)
    band = np.array([ff(float(t), 0.5) - ff(float(t), -0.5) for t in th]) / 2
    f_c = 0.05 + 0.15 * np.abs(DESIGN_MGR * np.sin(th))
    assert np.median(band / f_c) == pytest.approx(1.0, abs=0.5)
    assert np.all(band > 0)
