"""What ``sea run zero-impedance`` shows (scenarios.zero_impedance): zero_impedance.png,
recording.rrd and summary.json."""
from __future__ import annotations

from ..zero_impedance import NAME
from ..protocols.zero_impedance import UNITS
from .plotting import plt
from .rendering import rendering_presenter

__all__ = ["present", "figure"]


def figure(runs, speed):
    """Interaction torque against angle over the constant-velocity stretches, and in time."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for name, r in runs.items():
        traj, mask, rms = r.traj, r.used, r.metrics["rms_interaction_torque"]
        ax[0].plot(traj.theta[mask], traj.tau_ext[mask], ".", ms=1, label=f"{name}: RMS {rms:.3f} N m")
        ax[1].plot(traj.t, traj.tau_ext, lw=0.8, label=name)
    ax[0].axhline(0, color="k", lw=0.8)
    ax[0].set_xlabel("theta [rad]")
    ax[0].set_ylabel("interaction torque tau_ext [N m]")
    ax[0].set_title("constant-velocity stretches")
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("tau_ext [N m]")
    ax[1].set_title("whole run")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"Rendering zero impedance (paper Fig. 8): probe at +-{speed} rad/s")
    return fig


present = rendering_presenter(NAME, "zero_impedance.png", UNITS, lambda result: figure(result.runs, result.config.speed))
