"""What acts on the rig besides its motor, as hooks the loop (testbed.loop) calls with
their data precomputed per step: hand, wall, probe, mallet, payload changes.

A 1-DOF hand (:class:`~testbed.perturbation.HandPerturbation`) pushes with a torque
about the axis (``Rig.push_pad``); a tip hand (:class:`~testbed.tip_hand.TipHand`, any
n) pushes the pad with a world force.  The 1-DOF probe (``ProbeDrive``), the mallet and
the wall follow the actuator's circle; a tip probe (:class:`~testbed.tip_probe.TipProbe`,
any n) is driven through world points of the arm's plane (docs/arm.md section 9).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .chain import link_moments
from .perturbation import MalletThrow, ProbeDrive, Wall
from .rig import Rig
from .tip_hand import TipHand
from .tip_probe import TipProbe

__all__ = ["Environment", "environment", "tip_probe_targets"]


@dataclass(frozen=True)
class Environment:
    """What acts on the rig besides its motor, as hooks the loop calls with their data
    precomputed per step; a hook is None where the run has no such source."""

    # (physics step, control step, q, q_dot: per-joint lists) -> tau_wall
    push: Callable[[int, int, list, list], float] | None
    place_probe: Callable[[int], None] | None  # control step -> probe moved
    mallet_events: list | None  # per control step: a throw or a park (callables) or None
    mallet_flying: list | None  # per control step: the mallet is out after it
    tau_hand: np.ndarray | None  # N m per control step (1-DOF hand; None: a tip hand, logged by the loop)
    probe_theta: np.ndarray  # rad per control step, NaN without a probe
    mode: np.ndarray  # payload mode per control step
    #: [N m]: the link moments G_k of testbed.chain with the mounted payload (a payload
    #: change sets them); for n = 1 the friction law's m g r
    friction_moments: list
    f_hand: list | None = None  # a tip hand's world force per physics step, N (lists of 3)


def environment(rig: Rig, n: int, n_sub: int, hand, mallet, probe, wall, payloads=None) -> Environment:
    """The run's hooks for ``n`` control steps of ``n_sub`` physics steps each."""
    if rig.n != 1 and (mallet or isinstance(probe, ProbeDrive) or wall is not None or
                       (hand is not None and not isinstance(hand, TipHand))):
        raise ValueError(f"this rig has {rig.n} joints: its hand is a testbed.TipHand, its probe a testbed.TipProbe, "
                         "and the mallet and wall follow the 1-DOF actuator's circle (the arm's are issue 21's "
                         "scenarios item)")
    t_physics = np.arange(n * n_sub) * rig.dt
    tip = isinstance(hand, TipHand)
    f_hand = hand.force(t_physics).tolist() if tip else None
    hand_tau = hand.torque(t_physics) if hand is not None and not tip else np.zeros(n * n_sub)
    wall_torque = _wall_hook(wall, n, n_sub * rig.dt) if wall is not None else None
    if tip:
        push = _tip_hook(rig, f_hand)
    else:
        push = _pad_hook(rig, hand_tau.tolist(), wall_torque) if hand is not None or wall is not None else None
    events, flying = _mallet_schedule(rig, mallet, n, n_sub * rig.dt)
    moments = link_moments(_friction_mgrs(rig, rig.payloads.mode))
    if payloads is not None:
        mode = payloads.mode_at(np.arange(n) * (n_sub * rig.dt))
        events = _payload_events(rig, mode, moments, events)
    else:
        mode = np.full(n, rig.payloads.mode, dtype=np.int64)
    angle_probe = isinstance(probe, ProbeDrive)
    return Environment(push=push, place_probe=_probe_hook(rig, probe, n) if probe is not None else None,
                       mallet_events=events, mallet_flying=flying, tau_hand=None if tip else hand_tau[::n_sub][:n],
                       probe_theta=probe.theta[:n].astype(float) if angle_probe else np.full(n, np.nan),
                       mode=mode, friction_moments=moments, f_hand=f_hand)


def _friction_mgrs(rig: Rig, mode: int) -> list[float]:
    """Each joint's friction m g r (its law's, from the model unless given) plus the payload's, N m."""
    return [law.mgr + added for law, added in zip(rig.frictions, rig.payloads.added_mgrs(mode))]


def _payload_events(rig: Rig, mode: np.ndarray, moments: list, events: list | None) -> list | None:
    """The mallet's per-step events with a payload change added where ``mode`` changes
    (both at one step: the mallet's first); the change also sets the friction's moments."""
    changes = np.flatnonzero(np.diff(mode)) + 1
    if len(changes) == 0:
        return events
    events = list(events) if events is not None else [None] * len(mode)
    rack = rig.payloads

    def change(k: int, before) -> None:
        if before is not None:
            before()
        rack.select(k)
        moments[:] = link_moments(_friction_mgrs(rig, k))
    for i in changes.tolist():
        events[i] = functools.partial(change, int(mode[i]), events[i])
    return events


def _tip_hook(rig: Rig, f_hand: list) -> Callable[[int, int, list, list], float]:
    """A tip hand's world force of physics step k on the pad's centre of mass."""
    f = rig.data.xfrc_applied[rig.ids.pad_body]

    def tip_push(k: int, i: int, q: list, q_dot: list) -> float:
        f[0], f[1], f[2] = f_hand[k]
        return 0.0
    return tip_push


def _wall_hook(wall: Wall, n: int, dt: float) -> Callable[[int, float, float], float]:
    """Wall.torque at control step i as a closure over per-step lists (the same law)."""
    wall_theta, wall_side = wall.theta[:n].tolist(), wall.side[:n].tolist()
    # the wall's speed (rad/s); 0 where it (re)appears, as in Wall.torque
    speed = np.diff(wall.theta[:n], prepend=wall.theta[0]) * (1.0 / dt)
    speed[~np.isfinite(speed)] = 0.0
    speed = speed.tolist()
    stiffness, damping = float(wall.k), float(wall.b)

    def wall_torque(i: int, theta: float, theta_dot: float) -> float:
        side = wall_side[i]
        if side != 0.0:
            depth = side * (theta - wall_theta[i])
            if depth > 0.0:
                push = stiffness * depth + damping * side * (theta_dot - speed[i])
                if push > 0.0:
                    return -side * push
        return 0.0
    return wall_torque


def _pad_hook(rig: Rig, hand_tau: list, wall_torque) -> Callable[[int, int, list, list], float]:
    """Hand (per physics step k) and wall (per control step i) push the pad; returns tau_wall.
    1-DOF: ``q`` and ``q_dot`` hold the one angle and rate."""
    push_pad = rig.push_pad
    if wall_torque is None:
        def hand_push(k: int, i: int, q: list, q_dot: list) -> float:
            push_pad(hand_tau[k])
            return 0.0
        return hand_push

    def hand_and_wall_push(k: int, i: int, q: list, q_dot: list) -> float:
        tau_wall = wall_torque(i, q[0], q_dot[0])
        push_pad(hand_tau[k] + tau_wall)
        return tau_wall
    return hand_and_wall_push


def _probe_hook(rig: Rig, probe: ProbeDrive | TipProbe, n: int) -> Callable[[int], None]:
    """Moves the probe to its target of control step i (targets computed up front)."""
    targets = tip_probe_targets(rig, probe)[:n] if isinstance(probe, TipProbe) else rig.contact_points(probe.theta[:n])
    mocap = rig.data.mocap_pos[rig.ids.probe_mocap]

    def place_probe(i: int) -> None:
        mocap[:] = targets[i]
    return place_probe


def tip_probe_targets(rig: Rig, probe: TipProbe) -> np.ndarray:
    """World points (N, 3) m of a tip probe: its (x, z) in the arm's plane, y the pad's
    (constant: every hinge turns about the y axis)."""
    y = float(rig.data.xipos[rig.ids.pad_body][1])
    p = probe.position
    return np.column_stack([p[:, 0], np.full(len(p), y), p[:, 1]])


def _mallet_schedule(rig: Rig, mallet: Sequence[MalletThrow], n: int, dt: float):
    """Per control step: the throw or park due then (one per step, a late throw waits a
    step) and whether the mallet is in flight after it; (None, None) without throws."""
    throws = sorted(mallet, key=lambda s: s.t)
    if not throws:
        return None, None
    events, flying = [None] * n, [False] * n
    next_throw, park_at = 0, math.inf
    for i in range(n):
        t = i * dt
        if next_throw < len(throws) and t >= throws[next_throw].t:
            s = throws[next_throw]
            events[i] = functools.partial(rig.throw_mallet, s.speed, s.side, s.standoff)
            park_at = t + s.flight
            next_throw += 1
        elif t >= park_at:
            events[i] = rig.park_mallet
            park_at = math.inf
        flying[i] = park_at != math.inf
    return events, flying


