import mujoco
import numpy as np


def frictionless(rig):
    """Remove every friction and damping term from the rig's model, in place."""
    m = rig.model
    m.dof_frictionloss[:] = 0.0
    m.dof_damping[:] = 0.0
    m.tendon_damping[:] = 0.0
    return rig


def free_oscillation(rig, theta_init, theta_motor_init, duration, integrator=None):
    """Step MuJoCo alone (no controller, no rig friction) from rest; returns t, theta, theta_motor, energy."""
    m, d, ids = rig.model, rig.data, rig.ids
    # data.energy leaves sleeping trees out: the parked bodies' potential would drop out
    # of it when they fall asleep, so energy bookkeeping runs with sleep off
    m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    if integrator is not None:
        m.opt.integrator = integrator
    rig.reset(theta_init, theta_motor_init)
    n = int(round(duration / m.opt.timestep))
    out = np.empty((n, 4))
    for i in range(n):
        mujoco.mj_step(m, d)
        out[i] = (d.time, d.qpos[ids.load_qpos], d.qpos[ids.motor_qpos], d.energy[0] + d.energy[1])
    return out.T


def dominant_frequency(t, x):
    """Frequency (Hz) of an oscillation from its mean zero-crossing period."""
    x = x - x.mean()
    s = np.signbit(x)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    # linear interpolation of the crossing instants
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return 0.5 / np.mean(np.diff(tc))
