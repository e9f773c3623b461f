"""The figures and the recording of ``sea run passivity`` (presentation only; numerics
in scenarios.passivity and controllers)."""
from __future__ import annotations

import numpy as np

from ..cli.common import save_figure
from ..protocols.impedance import TANK_CAPACITY
from .plotting import plt
from .recording import Recording

__all__ = ["figures", "record"]


def figures(runs, walls, rings, c7, out, *, tol: float, state: tuple):
    """Every figure of the passivity scenario (presentation only); ``tol`` J, ``state``
    the ring-down (theta_0, theta_dot_0) drawn."""
    _fig_strikes(runs, out)
    _fig_margins(runs, out, tol)
    _fig_ringdown(rings, out, state)
    _fig_tank(runs, out)
    if c7 is not None:
        _fig_c7(*c7, out, tol)


def _fig_strikes(runs, out):
    """One strike sequence of gp (or the first): tau_ext, power, energy (paper Fig. 10)."""
    name = "gp" if "gp" in runs else next(iter(runs))
    pr = runs[name][0]
    traj, pe = pr.traj, pr.energy
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(traj.t, traj.tau_ext, lw=0.8, color="k")
    ax[0].set_ylabel("tau_ext [N m]")
    ax[0].set_title(f"Mallet strikes with the '{name}' feedforward (paper Fig. 10)")
    ax[1].plot(traj.t, pe.power, lw=0.8, label="port power tau_ext theta_dot")
    ax[1].plot(traj.t, pe.actuator_power, lw=0.8, alpha=0.7, label="power from actuator tau theta_dot")
    ax[1].set_ylabel("power [W]")
    ax[2].plot(traj.t, pe.energy, label="port energy E(t)")
    ax[2].plot(traj.t, pe.storage - pe.storage[0], label="stored S(t) - S(0)")
    ax[2].plot(traj.t, pe.margin, label="dissipated E - (S - S(0))")
    ax[2].set_ylabel("energy [J]")
    ax[2].set_xlabel("time [s]")
    for a in ax[1:]:
        a.legend(fontsize=8, loc="upper left")
    for a in ax:
        a.grid(alpha=0.3)
    save_figure(fig, out / "passivity.png")


def _fig_margins(runs, out, tol):
    # the output-strict margin: any drop below its running maximum is energy the loop made
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i, (n, seqs) in enumerate(runs.items()):
        r = seqs[0]
        tr = r.traj
        m = r.energy.margin - r.strict_damping * r.damping_work
        ax.plot(tr.t, m - np.maximum.accumulate(m), lw=1, color=f"C{i % 10}",
                ls="-" if "+" not in n else "--", label=f"{n}: worst {r.energy.strict.max_violation:.3f} J")
    ax.axhline(-tol, color="r", ls=":", lw=1, label="-tol")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("margin below its running max [J]")
    ax.set_title("Output-strict margin E - dS - delta int w v theta_dot, first strike sequence (below -tol = active)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    save_figure(fig, out / "passivity_margins.png")


def _fig_ringdown(rings, out, state):
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for i, (n, rr_) in enumerate(rings.items()):
        pr, v = rr_[0]
        ls = "-" if "+" not in n else "--"
        ax[0].plot(pr.traj.t, pr.traj.theta, lw=1, ls=ls, color=f"C{i % 10}",
                   label=f"{n}: {'decays' if v.decayed else 'does not decay'}")
        ax[1].plot(pr.traj.t, np.maximum(pr.energy.storage - pr.energy.storage.min(), 1e-9), lw=1, ls=ls,
                   color=f"C{i % 10}")
    th0, thd0 = state
    ax[0].set_title(f"Free ring-down from theta = {th0} rad, theta_dot = {thd0} rad/s (no contact)")
    ax[0].set_ylabel("theta [rad]")
    ax[0].set_ylim(-0.3, 0.3)  # a runaway (viscous-overcomp) leaves the frame for the joint limits
    ax[1].set_yscale("log")
    ax[1].set_ylabel("S(t) - min S [J] (load, controller, tank)")
    ax[1].set_xlabel("time [s]")
    ax[0].legend(fontsize=7, ncol=2)
    for a in ax:
        a.grid(alpha=0.3)
    save_figure(fig, out / "ringdown.png")


def _fig_tank(runs, out):
    guarded = [n for n in runs if runs[n][0].tank is not None]
    if guarded:
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for i, n in enumerate(guarded):
            r = runs[n][0]
            ax[0].plot(r.traj.t, r.tank.tank, lw=1, color=f"C{i}", label=n)
            ax[1].plot(r.traj.t, r.tank.scale, lw=0.8, color=f"C{i}")
        ax[0].axhline(TANK_CAPACITY, color="k", ls=":", lw=1, label="capacity")
        ax[0].set_ylabel("tank [J]")
        ax[0].set_title("Energy tank during the first strike sequence")
        ax[1].set_ylabel("residual scale alpha")
        ax[1].set_xlabel("time [s]")
        ax[0].legend(fontsize=8)
        for a in ax:
            a.grid(alpha=0.3)
        save_figure(fig, out / "tank.png")


def _fig_c7(wr, checks, out, tol):
    fig, ax = plt.subplots(2, 1, figsize=(10, 6))
    ax[0].plot(wr.traj.t, wr.traj.theta, color="k", lw=1, label="theta")
    ax[0].plot(wr.traj.t, np.where(wr.traj.tau_wall != 0, wr.traj.theta, np.nan), color="r", lw=2,
               label="in contact with the wall")
    ax[0].set_ylabel("theta [rad]")
    ax[0].set_xlabel("time [s]")
    ax[0].set_title("C7: the wall pushes the load to +-1 rad and lets go (gp feedforward)")
    ax[0].legend(fontsize=8)
    for name, d in checks.items():
        val = max(d["max_violation_J"], 1e-7)
        ax[1].bar(name, val, color="g" if d["passive"] else "r")
        ax[1].text(name, val * 1.3, f"{d['max_violation_J']:.2g} J", ha="center", fontsize=8)
    ax[1].set_yscale("log")
    ax[1].axhline(tol, color="k", ls=":", label="tol")
    ax[1].set_ylabel("worst interval violation [J]")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    ax[1].set_xlabel("storage potential used (green: passes, red: fails)")
    fig.tight_layout()
    save_figure(fig, out / "c7_wall.png")


def record(path, runs, walls):
    rec = Recording("sea-passivity", key=f"seed={next(iter(runs.values()))[0].traj.meta.get('seed')}")
    name = "gp" if "gp" in runs else next(iter(runs))
    r = runs[name][0]
    traj, pe = r.traj, r.energy
    rec.scalars("/power", traj.t, pe.power, name=f"port power ({name})")
    rec.scalars("/energy", traj.t, pe.energy, name=f"port energy ({name})")
    rec.scalars("/storage", traj.t, pe.storage - pe.storage[0], name="S(t) - S(0)")
    rec.scalars("/actuator_power", traj.t, pe.actuator_power, name="tau theta_dot")
    rec.scalars("/theta", traj.t, traj.theta, name="theta")
    rec.scalars("/tau", traj.t, traj.tau_meas, name="spring torque (sensor)")
    rec.scalars("/tau_ext", traj.t, traj.tau_ext, name="tau_ext (force sensor)")
    for n, seqs in runs.items():
        tr, p = seqs[0].traj, seqs[0].energy
        rec.scalars(f"/feedforward/{n}/power", tr.t, p.power, name=f"power ({n})")
        rec.scalars(f"/feedforward/{n}/energy", tr.t, p.energy, name=f"energy ({n})")
        rec.scalars(f"/feedforward/{n}/margin", tr.t, p.margin, name=f"margin ({n})")
    guarded = [n for n in runs if runs[n][0].tank is not None]
    if guarded:
        g = "gp-sgn+tank" if "gp-sgn+tank" in guarded else guarded[0]
        h, tr = runs[g][0].tank, runs[g][0].traj
        rec.scalars("/guard/tank", tr.t, h.tank, name=f"tank level ({g}), J")
        rec.scalars("/guard/scale", tr.t, h.scale, name=f"residual scale ({g})")
    w = walls[name]
    rec.scalars("/wall/theta", w.traj.t, w.traj.theta, name=f"theta, wall run ({name})")
    rec.scalars("/wall/tau_ext", w.traj.t, w.traj.tau_ext, name="tau_ext, wall run")
    rec.actuator_world(traj.t, traj.theta, traj.theta_motor, mallet_pos=traj.mallet_pos,
                       contact_radius=traj.meta["contact_radius"])
    return rec.save(path)
