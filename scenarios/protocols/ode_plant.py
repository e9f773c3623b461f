"""The identification run of ``sea run identify --plant ode``: the independent ODE plant.

testbed.ode_plant shares no code with the MuJoCo rig; this adapter maps the plant-family
knobs of scenarios.identify.IdentifyConfig (factors on the plant's own values, the
sensors' noise, bias and resolution, the torque loop, the filters, the pushes) onto it.
"""
from __future__ import annotations

import numpy as np

from learning import Dataset
from testbed import IdentificationSamples
from testbed import ode_plant as op

__all__ = ["simulate_ode"]

def simulate_ode(config, family_meta: dict, rig_amplitude: float) -> tuple:
    """The identification run on the independent ODE plant with ``config``'s family knobs
    (scenarios.identify.IdentifyConfig): the fields of IdentifyResult after the config
    (traj an OdeTrajectory, samples, pushes, dataset, plant, torque_loop, payloads).
    With ``config.payloads`` the payload changes come from their own stream (seed, 8),
    ``config.switches`` of them (default one per 12 s), so the pushes' draws stay."""
    c = config
    f = c.friction_scale
    plant = op.scaled(op.OdePlant(), inertia=c.inertia_scale, mgr=c.mgr_scale, coulomb=f * c.coulomb_scale,
                      load_dependence=f * c.load_friction_scale, stribeck_excess=c.stribeck_scale,
                      stribeck_speed=c.stribeck_speed_scale, viscous=f * c.viscous_scale)
    sensors = op.OdeSensors(encoder_bits=c.encoder_bits, torque_noise=c.torque_noise, torque_bias=c.torque_bias,
                            velocity_cutoff_hz=op.OdeSensors.velocity_cutoff_hz / c.velocity_filter_scale)
    d = op.OdeIdentification
    shapes = ((c.push_shape, 1.0 - c.release_share), ("ramp-release", c.release_share))
    amplitude = d.amplitude if c.amplitude == rig_amplitude else c.amplitude
    ident = d(duration=c.duration, passes=c.passes, amplitude=amplitude, torque_kp=d.torque_kp * c.torque_kp_scale,
              torque_kd=d.torque_kd * c.torque_kd_scale,
              rate_hz=c.rate_hz, filter_cutoff_hz=d.filter_cutoff_hz / c.velocity_filter_scale,
              pushes=dict(amplitude=tuple(c.push_amplitude), duty=c.push_duty, shapes=shapes) if c.perturb else None)
    payloads = None
    if c.payloads is not None:
        rng = np.random.default_rng([c.seed, 8])
        payloads = op.OdePayloads.random(c.payloads, c.duration, rng, switches=c.switches)
    run = op.simulate_identification(plant, sensors, ident, seed=c.seed, payloads=payloads)
    a = run.arrays()
    samples = IdentificationSamples(**a, tau_ext_abs=run.tau_ext_abs, meta=run.meta)
    meta = dict(run.meta, duration_s=c.duration, passes=c.passes, perturbed=c.perturb, rig=family_meta)
    return (run.traj, samples, run.pushes, Dataset(meta=meta, **a), run.plant,
            dict(Kp=ident.torque_kp, Kd=ident.torque_kd), payloads)
