"""Plant families, the tuning box and the evaluation box: named once, here (issue 18).

A family is a point of the identify knobs (scenarios.identify.IdentifyConfig, the
sweep keys of scenarios.sweep.spec) in the hard regime: pushes of 0.06-0.3 N m, 40 % of
them slow ramps released at once, torque-sensor noise 0.012 N m.  Seeds vary the
pushes and the noise.

* **Tuning box** (``TUNING_BOX``, ``TUNING_FAMILIES``, ``scenarios.protocols.tuning.FAMILY_SEEDS``): the MuJoCo
  rig only, its friction and noise between the reference and the hard regime.  Every
  default the learner chooses by a rule (learning.sem.selection) was chosen on these
  families and seeds and nothing else.
* **Evaluation box** (``EVALUATION_BOX``, ``EVALUATION_FAMILIES``, ``EVALUATION_SEEDS``):
  wider on every axis, and the independent ODE plant (testbed/ode_plant.py); each
  evaluation family is another simulator or lies outside the tuning box on at least
  two axes (``outside_tuning_box``).  Reported, never tuned on.

``examples/sweep-families.toml`` runs the evaluation families (the sweep key
``family``); tests/scenarios/test_families.py checks that it and the boxes agree.
"""
from __future__ import annotations

__all__ = ["HARD_REGIME", "TUNING_BOX", "EVALUATION_BOX", "TUNING_FAMILIES", "EVALUATION_FAMILIES", "FAMILIES",
           "EVALUATION_SEEDS", "EVALUATION_SEEDS_2", "EVALUATION_SEEDS_3",
           "family_knobs", "outside_tuning_box"]

#: The hard regime of issue 9 / 18 (every family's pushes and noise).
HARD_REGIME = dict(push_amplitude=[0.06, 0.3], release_share=0.4, torque_noise=0.012)

#: Ranges (low, high) or choices [..] of the knobs in the tuning box; knobs not named stay at 1 / default.
TUNING_BOX = dict(plant=["rig"], friction_scale=(1.0, 2.0), coulomb_scale=(1.0, 1.0), stribeck_scale=(1.0, 1.0),
                  torque_noise=(0.005, 0.012), push_shape=["smooth"], velocity_filter_scale=(1.0, 1.0),
                  torque_kp_scale=(1.0, 1.0), torque_bias=(0.0, 0.0), encoder_bits=(18, 18))
#: The evaluation box: wider on every axis, and both plants.
EVALUATION_BOX = dict(plant=["rig", "ode"], friction_scale=(0.5, 3.0), coulomb_scale=(0.5, 2.5),
                      stribeck_scale=(0.0, 2.5), torque_noise=(0.005, 0.012),
                      push_shape=["smooth", "trapezoid", "step"], velocity_filter_scale=(0.7, 1.5),
                      torque_kp_scale=(0.5, 1.5), torque_bias=(-0.03, 0.03), encoder_bits=(14, 18),
                      inertia_scale=(0.6, 1.6), mgr_scale=(0.6, 1.5), viscous_scale=(0.5, 3.0),
                      load_friction_scale=(0.0, 2.0), stribeck_speed_scale=(0.5, 2.0), torque_kd_scale=(0.5, 1.5))

#: Families in the tuning box: the rig at reference friction and at twice it (the hard regime of docs/sweeps.md).
TUNING_FAMILIES = {
    "tune-rig": dict(plant="rig", friction_scale=1.0),
    "tune-rig-2x": dict(plant="rig", friction_scale=2.0),
}
#: Families of the evaluation box, none used for a choice.
EVALUATION_FAMILIES = {
    # the rig with another friction law's parts, a softer torque loop, a wider filter, a biased 16-bit sensor, steps
    "rig-shifted": dict(plant="rig", friction_scale=1.5, coulomb_scale=1.6, stribeck_scale=2.0, viscous_scale=2.0,
                        torque_kp_scale=0.6, velocity_filter_scale=1.3, torque_bias=0.02, encoder_bits=16,
                        push_shape="step"),
    # the independent ODE plant as it is
    "ode": dict(plant="ode"),
    # the ODE plant heavier and stickier, trapezoid pushes, another filter and loop, a bias
    "ode-heavy": dict(plant="ode", inertia_scale=1.5, mgr_scale=1.4, coulomb_scale=2.0, stribeck_scale=2.0,
                      stribeck_speed_scale=0.6, viscous_scale=2.0, torque_kd_scale=1.4, velocity_filter_scale=0.7,
                      torque_bias=-0.02, encoder_bits=14, push_shape="trapezoid"),
    # the ODE plant light with little friction and a slow filter
    "ode-light": dict(plant="ode", inertia_scale=0.6, mgr_scale=0.6, coulomb_scale=0.5, load_friction_scale=0.0,
                      stribeck_scale=0.5, viscous_scale=0.5, torque_kp_scale=1.5, velocity_filter_scale=1.5),
}
FAMILIES = {**TUNING_FAMILIES, **EVALUATION_FAMILIES}
#: Identification seeds: tuning and evaluation never overlap (nor the project's earlier tuning seeds 0-59, 700-719, 900-919).
EVALUATION_SEEDS = tuple(range(3100, 3120))  # 3000-3002 were looked at while the families were set up
#: A second, fresh evaluation set (issue 18, after the label threshold was chosen from the data; never looked at
#: before the final evaluation): ``benchmarks/eval_families.py --seeds 3200-3219``.
EVALUATION_SEEDS_2 = tuple(range(3200, 3220))
#: A third fresh set, for identify's three-pass default (branch learn7; never looked at before that evaluation):
#: ``benchmarks/eval_families.py --seeds 3300-3319``.
EVALUATION_SEEDS_3 = tuple(range(3300, 3320))


def family_knobs(name: str) -> dict:
    """The identify knobs of family ``name``: the hard regime plus the family's own."""
    if name not in FAMILIES:
        raise ValueError(f"unknown plant family {name!r}; known: {', '.join(FAMILIES)}")
    return dict(HARD_REGIME, **FAMILIES[name])


def _inside(box: dict, key: str, value) -> bool:
    if key not in box:
        return value in (1.0, "rig", "smooth", 0.0, 18) or key in HARD_REGIME
    r = box[key]
    return value in r if isinstance(r, list) else r[0] <= value <= r[1]


def outside_tuning_box(knobs: dict) -> list[str]:
    """The knobs of ``knobs`` whose value lies outside ``TUNING_BOX``."""
    return [k for k, v in knobs.items() if k not in HARD_REGIME and not _inside(TUNING_BOX, k, v)]
