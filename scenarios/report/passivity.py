"""What ``sea run passivity`` shows (scenarios.passivity): the figures and recording.rrd
(scenarios.report.passivity_figures) and summary.json with the protocol."""
from __future__ import annotations

from pathlib import Path

from ..cli.common import Progress, versions, write_json
from ..protocols.impedance import COULOMB_C, TANK_CAPACITY, TANK_EFFICIENCY, VISCOUS_BETA_HAT
from ..passivity import NAME, PassivityResult
from ..protocols.passivity import (REST_HOLD, REST_SPEED, RING_DOWN_S, RING_DOWN_STATES, RING_FLOOR, RING_WINDOW, TOL,
                                   WALL_DEPTH, WALL_SPEED, delivered_summary)
from ..protocols.probe_cycles import PROBE_CYCLES
from .passivity_figures import figures, record
from .rendering import write_models

__all__ = ["present"]


def present(result: PassivityResult, out: Path, progress: Progress | None = None) -> dict:
    """Write the figures, recording.rrd and summary.json; returns the summary."""
    cfg, runs, walls, c7, wall = result.config, result.runs, result.walls, result.c7, result.wall
    overcomp, sequences, metrics = cfg.overcomp, result.sequences, result.metrics
    models = write_models(result.models, result.classify, out, progress)
    figures(runs, walls, result.rings, None if c7 is None else (walls["gp"], c7), out, tol=TOL,
             state=RING_DOWN_STATES[0])
    record(out / "recording.rrd", runs, walls)
    files = ["passivity.png", "passivity_margins.png", "ringdown.png"]
    files += ["tank.png"] if any(r[0].tank is not None for r in runs.values()) else []
    files += ["c7_wall.png"] if c7 is not None else []
    summary = dict(scenario=NAME, seed=cfg.seed, feedforward=metrics, tol_J=cfg.tol, c7=c7,
                   protocol=dict(K_imp=cfg.K_imp, B_imp=cfg.B_imp, theta_0=0.0,
                                 delivered_damping=delivered_summary(cfg), strikes_per_sequence=cfg.n_strikes,
                                 sequences=cfg.n_sequences, duration_s=cfg.duration, mallet_speed_m_s=[1.0, 3.0],
                                 viscous_beta_hat=VISCOUS_BETA_HAT if overcomp is None else overcomp,
                                 coulomb_c=COULOMB_C if overcomp is None else overcomp, guards=list(cfg.guards),
                                 tank=dict(capacity_J=TANK_CAPACITY, efficiency=TANK_EFFICIENCY),
                                 wall=dict(depth_rad=WALL_DEPTH, speed_rad_s=WALL_SPEED, k=wall.k, b=wall.b),
                                 ring_down=dict(states=[list(s) for s in RING_DOWN_STATES], duration_s=RING_DOWN_S,
                                                floor_J=RING_FLOOR, window_s=RING_WINDOW),
                                 probe_cycles=[dict(amplitude_rad=A, speed_rad_s=v, cycles=3) for A, v in PROBE_CYCLES],
                                 rest=dict(speed_rad_s=REST_SPEED, hold_s=REST_HOLD),
                                 verdict="passive iff, on every strike sequence, the wall run and the closed probe cycles, "
                                         "S(t2) - S(t1) <= E(t2) - E(t1) + tol and S(t2) - S(t1) <= E(t2) - E(t1) "
                                         "- delta int w v theta_dot + tol for all t1 < t2 with the load at rest at t1 "
                                         "(delta a tenth of the damping the "
                                         "loop delivers, v the velocity as the loop delivers it, w 0 where saturated), "
                                         "every free ring-down decays with no energy made, and so does the motion after "
                                         "each wall release (docs/passivity.md)",
                                 storage="load kinetic + gravity + virtual spring + potential of the feedforward's "
                                         "position part (erf form for gp and gp-sgn), both as clipped at tau_max, + the "
                                         "guard's tank level",
                                 strikes=[[dict(t=s.t, speed=s.speed, side=s.side) for s in seq] for seq in sequences]),
                   models=models,
                   units=dict(energy="J", power="W", torque="N m"),
                   files=dict(figures=files, recording="recording.rrd"),
                   versions=versions())
    write_json(out / "summary.json", summary)
    return summary
