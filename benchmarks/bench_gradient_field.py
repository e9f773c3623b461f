"""The gradient-field GP's fit at n = 330 poses x 2 joints against scikit-learn (issue 21).

Run on demand: ``.venv/bin/python benchmarks/bench_gradient_field.py [--repeats 5] [--n 330]``.

Data: the two-joint arm (models/arm2.xml), n poses along two incommensurate sines
(q1 = 1.2 sin(2 pi t / 8.25 s), q2 = 1.2 sin(2 pi t / (8.25 sqrt 2) s + 0.3), 20 Hz),
the torques that hold each pose from MuJoCo (``qfrc_bias`` at rest, the load joints,
the rotors at their zero) plus 0.01 N m white noise, seed 0.  Timed, interleaved, one
BLAS thread (threadpoolctl), median and range of ``repeats``:

* ``GradientFieldGP().fit(q, g)`` (the scalar potential observed through its gradient, a
  2n x 2n Gram; hyperparameters from 200 evenly spaced samples, the default), and once
  with ``hyper_max_samples=None`` (every sample) for its accuracy and its time (scikit-learn
  fits one shared kernel on a 330 x 330 Gram; ML-II on all samples here is on 660 x 660);
* one ``GaussianProcessRegressor`` fit with its optimiser on the same q and both joints'
  torques as two outputs (bench_learning._sklearn_fit: constant x ARD RBF + white noise,
  normalize_y), the target's baseline: ratio <= 1.

Also printed: each model's gradient error against MuJoCo on a 21 x 21 grid (RMS, N m),
and the work of each position-only feedforward around three circles in configuration
space (J; the gradient field's is 0 up to rounding, the per-joint models' is not), the
machine's load.
"""
from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_learning import _sklearn_fit  # noqa: E402

CIRCLES = (((0.0, 0.0), 0.5), ((0.3, -0.4), 0.6), ((-0.5, 0.5), 0.4))


def arm_gravity():
    """q (M, 2) rad -> the load joints' holding torques (M, 2) N m, from MuJoCo."""
    import mujoco

    from testbed import ARM2_MODEL_PATH, compile_model

    model = compile_model(ARM2_MODEL_PATH)
    data = mujoco.MjData(model)
    dofs = [model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"load_{k}_joint")] for k in (1, 2)]
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"load_{k}_joint")] for k in (1, 2)]

    def torques(q):
        out = np.empty_like(q)
        for i, qi in enumerate(q):
            mujoco.mj_resetData(model, data)
            data.qpos[adr] = qi
            mujoco.mj_forward(model, data)
            out[i] = data.qfrc_bias[dofs]
        return out

    return torques


def loop_work(field, centre, radius, m=4000) -> float:
    """J: the work of field(q) around a circle (periodic trapezoid rule)."""
    phi = 2 * np.pi * np.arange(m) / m
    q = np.asarray(centre) + radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    dq = radius * np.stack([-np.sin(phi), np.cos(phi)], axis=1)
    return float(np.sum(field(q) * dq) * 2 * np.pi / m)


def main() -> None:
    from threadpoolctl import threadpool_limits

    from learning.gp.gradient_field import GradientFieldGP

    args = sys.argv[1:]
    repeats = int(args[args.index("--repeats") + 1]) if "--repeats" in args else 5
    n = int(args[args.index("--n") + 1]) if "--n" in args else 330
    torques = arm_gravity()
    t = np.arange(n) / 20.0
    q = np.stack([1.2 * np.sin(2 * np.pi * t / 8.25), 1.2 * np.sin(2 * np.pi * t / (8.25 * np.sqrt(2)) + 0.3)], 1)
    g = torques(q) + 0.01 * np.random.default_rng(0).standard_normal(q.shape)
    ours, theirs = [], []
    with threadpool_limits(1):
        for _ in range(repeats):
            t0 = time.perf_counter()
            field = GradientFieldGP().fit(q, g)
            ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            sk, _ = _sklearn_fit(q, g)
            theirs.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        full = GradientFieldGP(hyper_max_samples=None).fit(q, g)  # ML-II on all samples, for comparison
        t_full = time.perf_counter() - t0
    mu, sd = q.mean(0), np.where(q.std(0) > 0, q.std(0), 1.0)

    def sk_field(x):
        return sk.predict((x - mu) / sd)

    a, b = statistics.median(ours), statistics.median(theirs)
    print(f"n = {n} poses x 2 joints, {repeats} repeats, one BLAS thread")
    print(f"GradientFieldGP.fit       {a:.3f} s [{min(ours):.3f}, {max(ours):.3f}]")
    print(f"sklearn GPR fit (2 outputs) {b:.3f} s [{min(theirs):.3f}, {max(theirs):.3f}]")
    print(f"ratio gradient field / sklearn = {a / b:.2f} (target <= 1)")
    print(f"hyperparameters from {field.hyper_samples_} of {n} samples: l = {np.round(field.lengthscale_, 3)} rad; "
          f"from all (once, {t_full:.2f} s, {t_full / b:.2f}x sklearn): l = {np.round(full.lengthscale_, 3)} rad")
    grid = np.stack(np.meshgrid(np.linspace(-1.1, 1.1, 21), np.linspace(-1.1, 1.1, 21)), -1).reshape(-1, 2)
    truth = torques(grid)
    for name, f in (("gradient field", field.gradient), ("  ML-II on all", full.gradient),
                    ("sklearn per joint", sk_field)):
        rms = np.sqrt(np.mean((f(grid) - truth) ** 2))
        works = ", ".join(f"{loop_work(f, c, r):+.2e}" for c, r in CIRCLES)
        print(f"{name:<18} grid RMS error {rms:.4f} N m; loop work around {len(CIRCLES)} circles: {works} J")
    print(f"machine load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
