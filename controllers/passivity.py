"""Port power, port energy and passivity verdicts (paper Sec. VI, VII-D; docs/passivity.md).

Sign convention: the port is the load/environment interface. ``tau_ext`` (N m) is the
torque the environment applies to the load, positive in +theta; P = tau_ext theta_dot
(W) is the power flowing *into* the actuator-plus-controller system, and
E(t) = integral_0^t P (J) the energy it has received. A passive system with storage
S(x) >= 0 satisfies S(t) - S(0) <= E(t) (the stored energy can only grow by what the
port supplied), and hence the textbook E(t) >= -S(0).

E(t) >= -S(0) alone misses mild over-compensation because Coulomb friction
dissipates what the controller injects; the storage form E(t) >= S(t) - S(0) - tol
from t = 0 (``storage_check``) misses injection after early dissipation.  The verdict
(docs/passivity.md) uses ``interval_check`` over every interval, with and without an
output-strict term, and ``ring_down_check``; the t = 0 and textbook forms are kept for
comparison.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.signal import lfilter

from .errors import SignalError

__all__ = [
    "step_power",
    "step_energy",
    "PassivityVerdict",
    "storage_check",
    "IntervalVerdict",
    "interval_check",
    "RingDownVerdict",
    "ring_down_check",
    "LoopDamping",
    "loop_damping",
    "Saturation",
    "saturation",
    "lagged_damping_work",
    "release_decay_check",
    "settled",
]


def _series(x: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise SignalError(f"{what} must be a 1-D time series, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SignalError(f"{what} contains NaN or inf; check the recording")
    return a


def _time(t: np.ndarray) -> np.ndarray:
    t = _series(t, "t (s)")
    if t.size < 1:
        raise SignalError("t (s) is empty; pass at least one sample")
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        raise SignalError("t (s) must be strictly increasing; sort or deduplicate samples")
    return t


def _same_length(t: np.ndarray, x: np.ndarray, what: str) -> None:
    if x.shape != t.shape:
        raise SignalError(f"{what} has {x.size} samples but t has {t.size}; they must match")


def step_power(torque: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
    """Power of a torque held over each step (W): torque_i (theta_dot_i + theta_dot_i+1) / 2.

    The torque logged at sample i acts over [t_i, t_i+1] (a digital controller and the
    simulator hold it: zero-order hold) while the velocity goes from theta_dot_i to
    theta_dot_i+1; the work it does is then torque_i times the distance, (theta_dot_i +
    theta_dot_i+1) / 2 dt for a linear change of speed: exact for the simulator's
    semi-implicit step, O(dt^3) per step otherwise.  Sampling P = tau theta_dot at t_i
    instead misses a mallet strike, whose impulse lasts a few steps and meets a load at
    rest (seen: 0.07 J lost per strike).  The last sample repeats its own velocity.
    """
    torque = _series(torque, "torque (N m)")
    theta_dot = _series(theta_dot, "theta_dot (rad/s)")
    if torque.shape != theta_dot.shape:
        raise SignalError(f"torque has {torque.size} samples but theta_dot has {theta_dot.size}; "
                          "they must be sampled together")
    v_next = np.append(theta_dot[1:], theta_dot[-1])
    return torque * 0.5 * (theta_dot + v_next)


def step_energy(t: np.ndarray, power: np.ndarray) -> np.ndarray:
    """E(t_i) = sum over steps j < i of P_j (t_j+1 - t_j) (J), E(t_0) = 0: the energy of
    :func:`step_power` up to each sample."""
    t = _time(t)
    power = _series(power, "power (W)")
    _same_length(t, power, "power (W)")
    return np.concatenate([[0.0], np.cumsum(power[:-1] * np.diff(t))])


@dataclass(frozen=True)
class PassivityVerdict:
    """Storage-based passivity verdict (the t = 0 form; docs/passivity.md).

    passive: E(t) >= S(t) - S(0) - tol at every sample;
    min_energy: min_t E(t) (J);
    min_margin: min_t [E(t) - (S(t) - S(0))] (J), negative when stored energy grew
      by more than the port supplied;
    worst_time: time (s) of min_margin;
    tol: J;
    textbook_passive: E(t) >= -(S(0) - S_lb) - tol at every sample, S_lb the lower
      bound that makes S - S_lb >= 0;
    textbook_min_margin: min_t [E(t) + S(0) - S_lb] (J);
    storage_lower_bound: S_lb (J).
    """

    passive: bool
    min_energy: float
    min_margin: float
    worst_time: float
    tol: float
    textbook_passive: bool
    textbook_min_margin: float
    storage_lower_bound: float


def storage_check(t: np.ndarray, port_energy: np.ndarray, storage: np.ndarray,
                  tol: float, storage_lower_bound: Optional[float] = None
                  ) -> PassivityVerdict:
    """Passivity verdict from port energy E(t) (J) and storage S(t) (J) along a run.

    Passive iff E(t) >= S(t) - S(0) - tol for all t: dissipation inequality
    S(t) - S(0) <= integral_0^t P (paper Sec. VI, S_dot <= theta_dot tau_int).
    ``tol`` (J) absorbs integration and sampling error and must be stated with the
    result, so it has no default.

    The textbook form E(t) >= -S(0) assumes S >= 0; S is shifted by
    ``storage_lower_bound`` (J; default min(0, min_t S(t)), the smallest shift that
    makes the recorded S non-negative; pass the analytic bound, e.g.
    ``potential_lower_bound``, when S can go lower off this trajectory).
    """
    t = _time(t)
    port_energy = _series(port_energy, "port_energy (J)")
    storage = _series(storage, "storage (J)")
    _same_length(t, port_energy, "port_energy (J)")
    _same_length(t, storage, "storage (J)")
    tol = float(tol)
    if not (math.isfinite(tol) and tol >= 0.0):
        raise SignalError(f"tol must be a finite energy >= 0 J, got {tol}")
    if storage_lower_bound is None:
        s_lb = min(0.0, float(storage.min()))
    else:
        s_lb = float(storage_lower_bound)
        if not math.isfinite(s_lb):
            raise SignalError(f"storage_lower_bound must be finite, got {s_lb}")
        if s_lb > float(storage.min()) + tol:
            raise SignalError(
                f"storage_lower_bound {s_lb:.6g} J is above the recorded storage minimum "
                f"{float(storage.min()):.6g} J, so it is not a lower bound; fix it or omit it")
    margin = port_energy - (storage - storage[0])
    k = int(np.argmin(margin))
    textbook_margin = port_energy + (storage[0] - s_lb)
    textbook_min = float(textbook_margin.min())
    return PassivityVerdict(
        passive=bool(margin[k] >= -tol),
        min_energy=float(port_energy.min()),
        min_margin=float(margin[k]),
        worst_time=float(t[k]),
        tol=tol,
        textbook_passive=bool(textbook_min >= -tol),
        textbook_min_margin=textbook_min,
        storage_lower_bound=s_lb,
    )


@dataclass(frozen=True)
class IntervalVerdict:
    """The dissipation inequality checked over every interval of a run.

    passive: max_violation <= tol;
    max_violation: max over t1 <= t2 of [S(t2) - S(t1)] - [E(t2) - E(t1)]
      + delta integral_t1^t2 theta_dot^2 (J); 0 when no interval violates it;
    t1, t2: the worst interval (s);
    damping: delta (N m s/rad), 0 for plain passivity, > 0 for output-strict;
    tol: J.
    """

    passive: bool
    max_violation: float
    t1: float
    t2: float
    damping: float
    tol: float


def interval_check(t: np.ndarray, port_energy: np.ndarray, storage: np.ndarray, tol: float, *,
                   damping: float = 0.0, theta_dot: Optional[np.ndarray] = None,
                   damping_work: Optional[np.ndarray] = None,
                   start_ok: Optional[np.ndarray] = None) -> IntervalVerdict:
    """Dissipation inequality over every interval, in O(n).

    Passive on the run iff for all t1 <= t2

        S(t2) - S(t1) <= E(t2) - E(t1) - delta integral_t1^t2 theta_dot^2 dt + tol,

    E the port energy (J), S the storage (J).  With delta = 0 this is Willems'
    dissipation inequality for the supply rate tau_ext theta_dot (Willems 1972,
    "Dissipative dynamical systems", Arch. Rational Mech. Anal. 45, eq. (2)), taken
    over every interval rather than from t = 0 only: energy a run dissipated early
    (a strike absorbed by friction) cannot hide energy injected later.  With delta >
    0 it is output strict passivity with output theta_dot (Khalil, Nonlinear
    Systems, 3rd ed., Def. 6.3: u y >= dS/dt + delta y^2): the loop must dissipate
    at least delta theta_dot^2 beyond what it stores.  Take delta = B_imp, the
    damping the impedance law promises.  Then a feedforward may spend the plant's
    own friction and nothing of the promised damping, and a self-sustained
    oscillation, which stores nothing new while integral theta_dot^2 grows without
    bound, fails within a few periods however lossy the plant is (an OSP system
    with a zero-state-observable storage is asymptotically stable, Khalil Lemma 6.7).

    The violation is the largest drop of the margin m(t) = E(t) - (S(t) - S(0)) -
    delta integral_0^t theta_dot^2: max_{t1 <= t2} m(t1) - m(t2), a running maximum.
    ``theta_dot`` (rad/s) is needed when ``damping`` > 0; its integral uses the
    trapezoid rule.  ``damping_work`` (J per unit damping, per sample, from 0) replaces
    integral_0^t theta_dot^2 when given: :func:`lagged_damping_work`, the work of a
    damper on the velocity as the torque loop delivers it, counted where it is not
    saturated.  ``start_ok`` (bool per sample): t1 only where true (:func:`settled`, why).
    """
    t, port_energy, storage = _time(t), _series(port_energy, "port_energy (J)"), _series(storage, "storage (J)")
    _same_length(t, port_energy, "port_energy (J)")
    _same_length(t, storage, "storage (J)")
    tol, damping = float(tol), float(damping)
    if not (math.isfinite(tol) and tol >= 0.0):
        raise SignalError(f"tol must be a finite energy >= 0 J, got {tol}")
    if not (math.isfinite(damping) and damping >= 0.0):
        raise SignalError(f"damping must be a finite N m s/rad >= 0, got {damping}")
    margin = port_energy - (storage - storage[0])
    ok = np.ones(t.shape, bool) if start_ok is None else np.asarray(start_ok, bool)
    _same_length(t, ok, "start_ok")
    if damping > 0.0 and damping_work is not None:
        work = _series(damping_work, "damping_work (J s/rad / N m)")
        _same_length(t, work, "damping_work")
        margin = margin - damping * work
    elif damping > 0.0:
        if theta_dot is None:
            raise SignalError("an output-strict check (damping > 0) needs theta_dot (rad/s)")
        theta_dot = _series(theta_dot, "theta_dot (rad/s)")
        _same_length(t, theta_dot, "theta_dot (rad/s)")
        margin = margin - damping * cumulative_trapezoid(theta_dot * theta_dot, t, initial=0.0)
    starts = np.where(ok, margin, -np.inf)
    peak = np.maximum.accumulate(starts)
    drop = np.where(np.isfinite(peak), peak - margin, 0.0)
    k2 = int(np.argmax(drop))
    k1, worst = int(np.argmax(starts[: k2 + 1])), float(drop[k2])
    return IntervalVerdict(passive=bool(worst <= tol), max_violation=worst, t1=float(t[k1]),
                           t2=float(t[k2]), damping=damping, tol=tol)


@dataclass(frozen=True)
class RingDownVerdict:
    """A free ring-down (no contact): does the motion decay, and is energy ever made?

    passive: ``dissipation.passive`` and (``decayed`` or damping == 0);
    decayed: the kinetic energy stays below ``floor`` over the last ``window`` s;
    settle_time: first time (s) after which the kinetic energy stays below
      ``floor``, or None;
    final_kinetic: max kinetic energy over the last ``window`` s (J);
    dissipation: the output-strict interval check with the promised damping;
    floor: J; window: s.
    """

    passive: bool
    decayed: bool
    settle_time: Optional[float]
    final_kinetic: float
    dissipation: IntervalVerdict
    floor: float
    window: float


def ring_down_check(t: np.ndarray, port_energy: np.ndarray, storage: np.ndarray, kinetic: np.ndarray,
                    theta_dot: np.ndarray, *, damping: float, tol: float, floor: float,
                    window: float, damping_work: Optional[np.ndarray] = None,
                    start: float = 0.0, start_ok: Optional[np.ndarray] = None) -> RingDownVerdict:
    """Verdict on a free ring-down from a displaced state.

    Active when energy is made over some interval beyond the promised damping
    (:func:`interval_check` with ``damping``), or, for a law that promises damping
    (``damping`` > 0), when the kinetic energy (J) has not fallen below ``floor`` to
    stay over the last ``window`` s: a law with delta > 0 cannot keep a free load
    moving (integral theta_dot^2 would grow without bound), so motion that does not
    decay is energy the loop makes.  A lossless system (damping 0, S constant)
    keeps moving and is not active.  ``damping_work``: see :func:`interval_check`.
    ``start`` (s): the interval checks begin this long after t[0]; the first steps of a
    ring-down from a state the torque loop did not make (the rotor started at the
    load's speed: 0.56 J at 15 rad/s) are the initial condition's, not the law's.
    ``start_ok``: where the intervals may begin (see :func:`interval_check`).
    """
    kinetic = _series(kinetic, "kinetic energy (J)")
    t = _time(t)
    _same_length(t, kinetic, "kinetic energy (J)")
    if not (math.isfinite(floor) and floor > 0.0 and math.isfinite(window) and 0.0 < window < t[-1] - t[0]):
        raise SignalError(f"floor must be > 0 J and window inside the run, got floor={floor}, window={window}")
    k = t >= t[0] + start
    pick = (lambda a: None if a is None else np.asarray(a, float)[k])
    diss = interval_check(t[k], pick(port_energy), pick(storage), tol, damping=damping, theta_dot=pick(theta_dot),
                          damping_work=pick(damping_work), start_ok=pick(start_ok))
    above = np.flatnonzero(kinetic >= floor)
    settle = None if above.size and above[-1] == t.size - 1 else (
        float(t[above[-1] + 1]) if above.size else float(t[0]))
    tail = t >= t[-1] - window
    final = float(kinetic[tail].max())
    decayed = final < floor
    return RingDownVerdict(passive=bool(diss.passive and (decayed or diss.damping == 0.0)), decayed=bool(decayed),
                           settle_time=settle, final_kinetic=final, dissipation=diss, floor=float(floor),
                           window=float(window))


@dataclass(frozen=True)
class LoopDamping:
    """The damping an impedance law K_imp, B_imp delivers through the SEA's torque loop.

    damping: N m s/rad, B_imp - K_imp lag (>= 0): the virtual spring acts on an angle
      ``lag`` old, -K_imp theta(t - lag) ~ -K_imp theta + K_imp lag theta_dot, a negative
      damping K_imp lag beside the promised B_imp;
    lag: s, the low-frequency group delay of the spring torque behind tau_des;
    velocity_lag: s, ``lag`` plus the velocity estimate's filter, the age of the
      velocity the damping term acts on.
    """

    damping: float
    lag: float
    velocity_lag: float


def loop_damping(K_imp: float, B_imp: float, *, Kp: float, Kd: float, dt: float,
                 velocity_cutoff_hz: float) -> LoopDamping:
    """Model of the damping delivered at the load by u = tau_des + Kp (tau_des - tau_s)
    - Kd d(tau_s)/dt (testbed/torque_loop.py).

    With the load held, tau_s / tau_des = (1 + Kp) / (J_m / k_s s^2 + (b_m / k_s + Kd) s
    + 1 + Kp), whose group delay at low frequency is Kd / (1 + Kp) (b_m / k_s is three
    orders smaller); the command is computed from the step's sensors and held one
    control step dt.  Defaults (Kp 8, Kd 0.06 s, 1 kHz): lag 7.7 ms, so K_imp 3.5
    costs 0.027 N m s/rad and K_imp 3.5, B_imp 0 is negatively damped, as the linear
    analysis of docs/design.md says.  The damping term acts on the velocity estimate,
    a first-order filter of ``velocity_cutoff_hz``, 1 / (2 pi f_c) older still.
    """
    lag = float(Kd) / (1.0 + float(Kp)) + float(dt)
    return LoopDamping(damping=max(0.0, float(B_imp) - float(K_imp) * lag), lag=lag,
                       velocity_lag=lag + 1.0 / (2.0 * math.pi * float(velocity_cutoff_hz)))


@dataclass(frozen=True)
class Saturation:
    """Where a run's command saturated.

    mask: per sample, tau_des or the motor command at its limit; steps: their count;
    longest_steps / longest_s: the longest unbroken stretch (samples, s).
    """

    mask: np.ndarray
    steps: int
    longest_steps: int
    longest_s: float


def saturation(tau_des: np.ndarray, u: np.ndarray, tau_max: float, dt: float) -> Saturation:
    """Saturated samples: |tau_des| or |u| (N m) at ``tau_max`` (both are clipped to it exactly)."""
    tau_des, u = _series(tau_des, "tau_des (N m)"), _series(u, "u (N m)")
    mask = (np.abs(tau_des) >= tau_max) | (np.abs(u) >= tau_max)
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    longest = int((ends - starts).max()) if starts.size else 0
    mask.setflags(write=False)
    return Saturation(mask, int(mask.sum()), longest, longest * float(dt))


def lagged_damping_work(t: np.ndarray, theta_dot: np.ndarray, lag: float, *,
                        saturated: Optional[np.ndarray] = None, settle: float = 0.0) -> np.ndarray:
    """integral_0^t w v theta_dot (J per N m s/rad): the work a unit damper does on the
    load when it acts on v, the velocity ``lag`` s old (a first-order lag, v' = (theta_dot
    - v) / lag), and only while the command is not saturated (w = 0 on ``saturated``
    samples and ``settle`` s after each).

    v theta_dot = v^2 + lag v v': the work is integral v^2 plus the lag state's energy
    lag / 2 v^2, so a loop that renders the damper with that lag meets the bound exactly,
    and a loop that stops dissipating (a self-oscillation) fails it as it fails the
    plain one.  A saturated command delivers less damping than promised
    (sat(f + d) - sat(f) is smaller than d), none when clipped outright.
    """
    t, theta_dot = _time(t), _series(theta_dot, "theta_dot (rad/s)")
    _same_length(t, theta_dot, "theta_dot (rad/s)")
    dt = np.diff(t)
    v = np.empty_like(theta_dot)
    if lag > 0.0:
        a = 1.0 - math.exp(-float(np.median(dt)) / lag) if dt.size else 1.0
        v = lfilter([a], [1.0, -(1.0 - a)], theta_dot)
    else:
        v[:] = theta_dot
    w = np.ones_like(theta_dot)
    if saturated is not None:
        sat = np.asarray(saturated, bool)
        n = int(round(settle / float(np.median(dt)))) if dt.size else 0
        w[np.convolve(sat.astype(float), np.ones(n + 1))[: sat.size] > 0] = 0.0
    return np.concatenate([[0.0], np.cumsum((w * v * theta_dot)[:-1] * dt)])


def release_decay_check(t: np.ndarray, kinetic: np.ndarray, contact: np.ndarray, *, floor: float,
                        window: float, ratio: float = 0.1,
                        storage: Optional[np.ndarray] = None) -> list[tuple[float, float, float, bool]]:
    """After each release from a contact: does the motion decay before the next one?

    For every free stretch (``contact`` false) that follows a contact and lasts more
    than 2 ``window`` s: (release time s, max kinetic energy J over the stretch's first
    and last ``window`` s, decayed).  Decayed: the last is below ``floor`` J, or below
    ``ratio`` times the first (an overdamped load still creeping home is decaying; a
    ring that keeps its amplitude is not), or, with ``storage`` (J, the verdict's S,
    a guard's tank included), the storage fell over the last ``window`` s by more than
    the motion's largest kinetic energy there: the motion is paid for by a storage
    that is bounded below and running down, so it cannot last (a load gliding down
    the residual slope of its compensated gravity, or driven by a guard's tank while
    the tank drains).  A self-sustained oscillation keeps S level to within its
    kinetic energy, so it stays not decayed.
    """
    t, kinetic = _time(t), _series(kinetic, "kinetic energy (J)")
    contact = np.asarray(contact, bool)
    S = None if storage is None else _series(storage, "storage (J)")
    edges = np.diff(np.concatenate([[1], contact.astype(np.int8), [1]]))
    out = []
    for a, b in zip(np.flatnonzero(edges == -1), np.flatnonzero(edges == 1)):
        if a == 0 or t[b - 1] - t[a] <= 2.0 * window:
            continue
        span = np.arange(a, b)
        first = float(kinetic[span[t[span] <= t[a] + window]].max())
        tail = span[t[span] >= t[b - 1] - window]
        last = float(kinetic[tail].max())
        paid = S is not None and float(S[tail[0]] - S[tail[-1]]) > last
        out.append((float(t[a]), first, last, bool(last < floor or last < ratio * first or paid)))
    return out


def settled(t: np.ndarray, theta_dot: np.ndarray, *, speed: float, hold: float) -> np.ndarray:
    """Samples where the load has been at rest, |theta_dot| < ``speed`` rad/s, for the
    last ``hold`` s (the first sample: at rest then); ``interval_check``'s ``start_ok``.

    The storage S books the load and the controller's potentials, not what the SEA holds
    while it moves (the rotor, the spring's swing, the torque loop's lag, a delay line).
    At rest, ``hold`` s after the last motion (longer than those memories), that
    unbooked energy is at its floor, so a passive loop obeys the dissipation inequality
    from every rest to any later time, whatever it holds on the way; from a state at
    speed it may give back what it held (issue 19: plain impedance at K_imp 3.5, B_imp 0
    gains 0.14 J over 75 ms after a wall release at 20 rad/s, and yet every closed cycle
    takes energy).  A loop that makes energy still fails from the last rest before it,
    unless what the plant dissipated since that rest paid for it
    (``tests/controllers/test_rest_intervals.py``; docs/passivity.md).
    """
    t, theta_dot = _time(t), _series(theta_dot, "theta_dot (rad/s)")
    _same_length(t, theta_dot, "theta_dot (rad/s)")
    moving = np.abs(theta_dot) >= speed
    n = int(round(hold / float(np.median(np.diff(t))))) if t.size > 1 else 0
    ok = np.convolve(moving.astype(float), np.ones(n + 1))[: t.size] == 0.0
    ok[0] = not moving[0]
    ok.setflags(write=False)
    return ok
