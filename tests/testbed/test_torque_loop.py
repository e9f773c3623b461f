"""The SEA torque loop against its design: rise time, overshoot, steady state."""
import numpy as np
import pytest

from testbed import TorqueLoop, TorqueLoopGains, run

# Design (testbed/torque_loop.py): ~8 ms rise, <1 % overshoot on a clamped load.
RISE_MAX_S = 0.012
OVERSHOOT_MAX = 0.01
STEADY_RTOL = 0.01  # motor Coulomb 0.1 N m / (1 + Kp) = 0.011 N m at most on a 1 N m step


def _step(rig, step=1.0, t_step=0.05, duration=0.3):
    tr = run(rig, lambda t, th, thd: step if t >= t_step else 0.0, duration)
    on = tr.t >= t_step
    t, y = tr.t[on] - t_step, tr.tau_spring[on] - tr.tau_spring[0]
    return t, y


def test_step_on_clamped_load(rig):
    rig.clamp("load")
    t, y = _step(rig)
    rise = t[np.argmax(y >= 0.9)] - t[np.argmax(y >= 0.1)]
    assert 0.002 < rise < RISE_MAX_S
    assert y.max() - 1.0 < OVERSHOOT_MAX
    assert y[-50:].mean() == pytest.approx(1.0, rel=STEADY_RTOL)


def test_torque_loop_saturates_at_motor_limit():
    loop = TorqueLoop(TorqueLoopGains(), 1e-3, tau_max=5.0)
    assert loop(10.0, 0.0) == 5.0
    assert loop(-10.0, 0.0) == -5.0


def test_gains_validated():
    with pytest.raises(ValueError, match="gains must be >= 0"):
        TorqueLoopGains(Kp=-1.0)
