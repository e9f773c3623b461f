"""What ``sea run stiffness`` shows (scenarios.stiffness): stiffness.png, recording.rrd
and summary.json."""
from __future__ import annotations

import numpy as np

from ..stiffness import NAME
from ..protocols.stiffness import AMPLITUDE, UNITS
from .plotting import plt
from .rendering import rendering_presenter

__all__ = ["present", "figure"]


def figure(runs, K_imp, theta_0):
    """Interaction torque against angle per feedforward, beside the ideal line."""
    fig, ax = plt.subplots(figsize=(7.5, 6))
    x = np.linspace(theta_0 - AMPLITUDE, theta_0 + AMPLITUDE, 2)
    ax.plot(x, K_imp * (x - theta_0), "k--", lw=1.5, label=f"ideal K = {K_imp}")
    for name, r in runs.items():
        traj, use, m = r.traj, r.used, r.metrics
        ax.plot(traj.theta[use], traj.tau_ext[use], lw=0.8,
                label=f"{name}: slope {m['stiffness_slope']:.2f}, RMS line error {m['rms_line_error']:.3f} N m")
    ax.set_xlabel("theta [rad]")
    ax.set_ylabel("interaction torque tau_ext [N m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Rendering a pure stiffness K_imp = {K_imp} N m/rad (paper Fig. 9)")
    return fig


present = rendering_presenter(NAME, "stiffness.png", UNITS,
                              lambda result: figure(result.runs, result.config.K_imp, result.config.theta_0))
