"""An independent plant: a load on a series spring as a numpy ODE, sharing no code with the rig.

The learner must also be judged on a simulator it was not built with (issue 18).  This
module imports nothing from ``testbed`` (nor MuJoCo): its physics, friction law,
sensors, torque loop, exploration path, hand pushes and filters are its own, and each
differs from the MuJoCo rig's (docs/design.md section 2) on purpose:

* plant: rotor (J_m) -> torsion spring (k) -> load (J, gravity m g r sin theta), two
  coupled second-order ODEs integrated by fixed-step RK4 (substeps chosen for
  stability of the stiffest friction slope), not a constraint solver;
* friction: a smooth law, f = f_c(theta) (1 + e / (1 + (v / v_s)^2)) tanh(v / v_eps)
  + b v with f_c = c0 + c1 |m g r sin theta| (the rig: an implicit Coulomb constraint,
  a Gaussian Stribeck curve); the load creeps at standstill, the rig's sticks;
* sensors: encoders of ``encoder_bits``, spring torque from the encoder difference
  with white noise and a constant bias; the PD's velocity a first-order dirty
  derivative;
* dataset filter: zero-phase Butterworth low-pass (``scipy.signal.filtfilt``) and
  central differences (the rig: Savitzky-Golay);
* exploration: a rounded triangle wave (the rig: a sine), pushes of four shapes
  (smooth sin^2 bump, trapezoid, ramp-release, step);
* payloads (``OdePayloads``): a point mass at ``PAYLOAD_RADIUS`` on the load, changed at
  seeded times, adds m g r to the gravity load and m r^2 to the inertia (the rig mounts
  MuJoCo bodies by welds).

:func:`simulate_identification` returns the dataset contract's arrays (docs/design.md
section 5) as plain numpy; ``learning.Dataset(**run.arrays(), meta=run.meta)`` checks them.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy.signal import butter, filtfilt

__all__ = ["SmoothFriction", "OdePlant", "OdeSensors", "Push", "PushSchedule", "PUSH_SHAPES", "OdeIdentification",
           "OdeTrajectory", "OdeRun", "simulate_identification", "rk4_step", "scaled", "LABEL_THRESHOLDS_NM",
           "OdePayloads", "with_payload", "PAYLOAD_RADIUS"]

#: Shapes of a push: sin^2 bump over the whole push, linear ramps and a flat top,
#: a slow ramp let go at once, a flat push switched on and off at once.
PUSH_SHAPES = ("smooth", "trapezoid", "ramp-release", "step")
#: N m: ground truth of a sample by its window mean |tau_ext| (the contract's meaning).
LABEL_THRESHOLDS_NM = (0.02, 0.05)
#: m: where a payload's point mass sits on the load (the CLI's masses are "kg at 0.10 m").
PAYLOAD_RADIUS = 0.10
#: m/s^2
GRAVITY = 9.81


@dataclass(frozen=True)
class SmoothFriction:
    """f(theta, v) = f_c (1 + stribeck_excess / (1 + (v / stribeck_speed)^2)) tanh(v / smoothing_speed)
    + viscous v  (N m), f_c = coulomb + load_dependence |mgr sin theta|: a Lorentzian Stribeck
    dip (the rig's is Gaussian) and a smooth sign; every term is smooth in v, so RK4 keeps
    its order through reversals.

    coulomb N m; load_dependence -; stribeck_excess - (static over Coulomb minus 1);
    stribeck_speed rad/s; viscous N m s/rad; smoothing_speed rad/s.
    """

    coulomb: float = 0.04  # N m
    load_dependence: float = 0.2  # - (share of |m g r sin theta|)
    stribeck_excess: float = 0.4  # - (static over Coulomb, minus 1)
    stribeck_speed: float = 0.05  # rad/s
    viscous: float = 0.015  # N m s/rad
    smoothing_speed: float = 0.02  # rad/s (the tanh's width)

    def __post_init__(self):
        for k, v in asdict(self).items():
            if not (math.isfinite(v) and v >= 0) or (k.endswith("speed") and v == 0):
                raise ValueError(f"SmoothFriction.{k} must be {'> 0' if k.endswith('speed') else '>= 0'}"
                                 f", got {v}")

    def torque(self, theta: float, v: float, mgr: float) -> float:
        """Friction torque opposing the load's motion at (theta rad, v rad/s), N m."""
        fc = self.coulomb + self.load_dependence * abs(mgr * math.sin(theta))
        x = v / self.stribeck_speed
        s = 1.0 + self.stribeck_excess / (1.0 + x * x)
        return fc * s * math.tanh(v / self.smoothing_speed) + self.viscous * v

    def max_slope(self, mgr: float) -> float:
        """Upper bound of |df/dv| (N m s/rad): the stiffness that sets the integrator's step."""
        return (self.coulomb + self.load_dependence * mgr) * (1.0 + self.stribeck_excess) / self.smoothing_speed \
            + self.viscous


@dataclass(frozen=True)
class OdePlant:
    """Rotor, spring, load (SI): rotor_inertia kg m^2, spring N m/rad, load_inertia kg m^2
    (about the axis), mgr N m, rotor_viscous N m s/rad, rotor_coulomb N m (tanh at
    ``friction.smoothing_speed``), friction the load's law, contact_radius m, torque_max N m."""

    rotor_inertia: float = 0.004  # kg m^2 (reflected)
    spring: float = 25.0  # N m/rad
    load_inertia: float = 0.0105  # kg m^2 about the axis
    mgr: float = 0.88  # N m (m g r)
    rotor_viscous: float = 0.04  # N m s/rad
    rotor_coulomb: float = 0.06  # N m
    friction: SmoothFriction = field(default_factory=SmoothFriction)
    contact_radius: float = 0.11  # m
    torque_max: float = 5.0  # N m

    def __post_init__(self):
        for k in ("rotor_inertia", "spring", "load_inertia", "contact_radius", "torque_max"):
            if not (math.isfinite(getattr(self, k)) and getattr(self, k) > 0):
                raise ValueError(f"OdePlant.{k} must be positive, got {getattr(self, k)}")
        for k in ("mgr", "rotor_viscous", "rotor_coulomb"):
            if not (math.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise ValueError(f"OdePlant.{k} must be >= 0, got {getattr(self, k)}")

    def derivatives(self, s: tuple, u: float, tau_ext: float) -> tuple:
        """d/dt of the state (theta_m, omega_m, theta, omega) under motor torque u and
        external torque tau_ext on the load (N m)."""
        thm, wm, th, w = s
        tau_s = self.spring * (thm - th)
        fm = self.rotor_coulomb * math.tanh(wm / self.friction.smoothing_speed) + self.rotor_viscous * wm
        dwm = (u - tau_s - fm) / self.rotor_inertia
        dw = (tau_s - self.mgr * math.sin(th) - self.friction.torque(th, w, self.mgr) + tau_ext) / self.load_inertia
        return wm, dwm, w, dw

    def energy(self, s) -> float:
        """Kinetic + spring + gravity energy (J) of state ``s``; theta = 0 hangs down."""
        thm, wm, th, w = s
        return 0.5 * (self.rotor_inertia * wm * wm + self.load_inertia * w * w
                      + self.spring * (thm - th) ** 2) + self.mgr * (1.0 - math.cos(th))

    def stable_substeps(self, dt: float) -> int:
        """RK4 substeps per ``dt`` keeping lambda h <= 0.4 for the stiffest linear part
        (friction slopes over inertias, the spring's frequency)."""
        lam = max(self.friction.max_slope(self.mgr) / self.load_inertia,
                  (self.rotor_coulomb / self.friction.smoothing_speed + self.rotor_viscous) / self.rotor_inertia,
                  math.sqrt(self.spring * (1 / self.rotor_inertia + 1 / self.load_inertia)))
        return max(1, math.ceil(dt * lam / 0.4))


def rk4_step(plant: OdePlant, s: tuple, u: float, tau_ext: float, h: float) -> tuple:
    """One classical Runge-Kutta step of ``h`` s with u and tau_ext held."""
    f = plant.derivatives
    k1 = f(s, u, tau_ext)
    k2 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k1)), u, tau_ext)
    k3 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k2)), u, tau_ext)
    k4 = f(tuple(a + h * b for a, b in zip(s, k3)), u, tau_ext)
    return tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))


@dataclass(frozen=True)
class OdeSensors:
    """encoder_bits (counts per revolution 2**bits, both encoders); torque_noise N m (white
    std); torque_bias N m (constant offset of the spring-torque reading);
    velocity_cutoff_hz: the PD's dirty derivative of the load encoder."""

    encoder_bits: int = 16  # 2**bits counts per revolution
    torque_noise: float = 0.005  # N m (white, std)
    torque_bias: float = 0.0  # N m
    velocity_cutoff_hz: float = 40.0  # Hz

    def __post_init__(self):
        if isinstance(self.encoder_bits, bool) or not 8 <= int(self.encoder_bits) <= 32:
            raise ValueError(f"encoder_bits must be in [8, 32], got {self.encoder_bits}")
        if not (self.torque_noise >= 0 and math.isfinite(self.torque_bias) and self.velocity_cutoff_hz > 0):
            raise ValueError("need torque_noise >= 0 N m, a finite torque_bias and velocity_cutoff_hz > 0")

    def quantise(self, angle: float) -> float:
        q = 2.0 * math.pi / 2 ** int(self.encoder_bits)
        return round(angle / q) * q


@dataclass(frozen=True)
class Push:
    """One push: onset s, duration s, amplitude N m (signed, about the axis), shape."""

    onset: float
    duration: float
    amplitude: float
    shape: str


@dataclass(frozen=True)
class PushSchedule:
    """Pushes on the load (a tuple of ``Push``)."""

    episodes: tuple

    def share_of(self, duration: float) -> float:
        """Fraction of a run of ``duration`` s spent pushing."""
        return sum(e.duration for e in self.episodes) / duration

    @classmethod
    def random(cls, duration: float, rng: np.random.Generator, *, amplitude=(0.1, 0.8), duty: float = 0.3,
               shapes=(("smooth", 1.0),), length=(0.3, 1.5), quiet_start: float = 1.0) -> "PushSchedule":
        """Pushes with |amplitude| uniform in ``amplitude``, lengths uniform in ``length`` and
        gaps drawn so that about ``duty`` of the time is pushed; shapes by the weights of
        ``shapes`` ((name, weight), ...)."""
        names = [s for s, _ in shapes]
        w = np.array([float(x) for _, x in shapes])
        bad = [s for s in names if s not in PUSH_SHAPES]
        if bad or not (np.all(w >= 0) and w.sum() > 0):
            raise ValueError(f"push shapes must be from {PUSH_SHAPES} with weights >= 0 (not all 0), got {shapes!r}")
        if not 0.0 < duty < 1.0:
            raise ValueError(f"push duty must be in (0, 1), got {duty}")
        mean_gap = 0.5 * (length[0] + length[1]) * (1.0 - duty) / duty
        eps, t = [], quiet_start + rng.exponential(0.5 * mean_gap)
        while True:
            d = float(rng.uniform(*length))
            if t + d > duration - 0.5:
                break
            a = float(rng.uniform(*amplitude)) * (1.0 if rng.random() < 0.5 else -1.0)
            eps.append(Push(float(t), d, a, names[int(rng.choice(len(names), p=w / w.sum()))]))
            t += d + float(rng.uniform(0.2, 1.8)) * mean_gap
        return cls(tuple(eps))

    def torque(self, t: np.ndarray) -> np.ndarray:
        """Push torque on the load at times t (s), N m."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for e in self.episodes:
            onset, d, a, shape = e.onset, e.duration, e.amplitude, e.shape
            s = (t - onset) / d
            inside = (s >= 0) & (s < 1)
            if shape == "smooth":
                g = np.sin(np.pi * s) ** 2
            elif shape == "trapezoid":
                g = np.clip(np.minimum(s, 1 - s) / 0.2, 0, 1)
            elif shape == "ramp-release":
                g = s
            else:
                g = np.ones_like(s)
            out += np.where(inside, a * g, 0.0)
        return out


def with_payload(plant: "OdePlant", mass: float, radius: float = PAYLOAD_RADIUS) -> "OdePlant":
    """``plant`` carrying a point mass of ``mass`` kg at ``radius`` m on the load."""
    return replace(plant, load_inertia=plant.load_inertia + mass * radius ** 2, mgr=plant.mgr + mass * GRAVITY * radius)


@dataclass(frozen=True)
class OdePayloads:
    """Payload changes: masses (kg, one per mode), the initial mode, switch times (s) and the
    mode after each switch."""

    masses: tuple
    initial: int
    times: tuple
    modes: tuple

    def __post_init__(self):
        K = len(self.masses)
        if not (K >= 1 and all(math.isfinite(m) and m >= 0 for m in self.masses)):
            raise ValueError(f"payload masses must be >= 0 kg, got {self.masses}")
        if len(self.times) != len(self.modes) or any(not 0 <= k < K for k in (self.initial, *self.modes)):
            raise ValueError("need one mode in 0..K-1 per switch time, and an initial mode")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"payload switch times must increase, got {self.times}")

    @classmethod
    def random(cls, masses, duration: float, rng: np.random.Generator, *, switches: int | None = None,
               every: float = 12.0, dwell: float = 8.25) -> "OdePayloads":
        """``switches`` changes (None: one per ``every`` s, at least one), each stretch at least
        ``dwell`` s (shrunk to fit), switch times uniform in what is left; modes cycle through
        shuffled orders of all masses, never the same twice in a row."""
        K = len(masses)
        n_sw = max(1, int(duration // every)) if switches is None else int(switches)
        if K < 2 and n_sw > 0:
            raise ValueError("payload changes need at least 2 masses")
        dwell = min(dwell, duration / (n_sw + 2))
        slack = duration - (n_sw + 1) * dwell
        cuts = np.sort(rng.uniform(0.0, slack, n_sw))
        times = tuple(float(c + (i + 1) * dwell) for i, c in enumerate(cuts))
        seq = []
        while len(seq) < n_sw + 1:
            order = [int(k) for k in rng.permutation(K)]
            if seq and order[0] == seq[-1]:
                order.reverse()
            seq += order
        return cls(tuple(float(m) for m in masses), seq[0], times, tuple(seq[1:n_sw + 1]))

    def mode_at(self, t: np.ndarray) -> np.ndarray:
        """Mode (int) at times ``t`` (s)."""
        return np.array((self.initial, *self.modes), dtype=np.int64)[np.searchsorted(self.times, t, side="right")]


@dataclass(frozen=True)
class OdeIdentification:
    """The identification run of this plant (SI): duration s, passes (sweeps of the range),
    amplitude rad of the rounded triangle path, pd_kp N m/rad, pd_kd N m s/rad, torque_kp -,
    torque_kd s (u = tau_des + Kp (tau_des - tau_s) - Kd d tau_s/dt, derivative through a
    first-order filter at derivative_cutoff_hz), control_hz, rate_hz (dataset),
    filter_cutoff_hz (Butterworth, order 2, zero phase), pushes (None: no pushes) as the
    keyword arguments of PushSchedule.random."""

    duration: float = 20.0  # s
    passes: int = 2  # sweeps of the range
    amplitude: float = 1.25  # rad
    pd_kp: float = 25.0  # N m/rad
    pd_kd: float = 0.6  # N m s/rad
    torque_kp: float = 6.0  # -
    torque_kd: float = 0.04  # s
    derivative_cutoff_hz: float = 80.0  # Hz
    control_hz: float = 1000.0  # Hz
    rate_hz: float = 20.0  # Hz (dataset)
    filter_cutoff_hz: float = 5.0  # Hz
    pushes: dict | None = field(default_factory=dict)

    def __post_init__(self):
        per = self.control_hz / self.rate_hz
        if not (self.duration > 0 and self.passes >= 1 and 0 < self.amplitude <= 1.5):
            raise ValueError("need duration > 0 s, passes >= 1 and amplitude in (0, 1.5] rad")
        if abs(per - round(per)) > 1e-9 or round(per) < 1:
            raise ValueError(f"rate_hz {self.rate_hz} must divide control_hz {self.control_hz}")
        if not 0 < self.filter_cutoff_hz < 0.5 * self.control_hz:
            raise ValueError(f"filter_cutoff_hz must be in (0, {0.5 * self.control_hz}) Hz")

    def reference(self, t: float) -> tuple[float, float]:
        """Rounded triangle wave: angle (rad) and velocity (rad/s) at time t."""
        k, w = 0.97, 2.0 * math.pi * self.passes / self.duration
        c = self.amplitude / math.asin(k)
        s = k * math.sin(w * t)
        return c * math.asin(s), c * k * w * math.cos(w * t) / math.sqrt(1.0 - s * s)


@dataclass(frozen=True)
class OdeTrajectory:
    """The run at the control rate (read-only arrays): t s, dt s, theta and theta_motor (true,
    rad), theta_dot (true, rad/s), theta_meas (encoder), theta_dot_meas (the PD's estimate),
    tau_meas (spring-torque sensor), tau_ext (the pushes, N m)."""

    t: np.ndarray  # s
    dt: float  # s
    theta: np.ndarray  # rad (true)
    theta_dot: np.ndarray  # rad/s (true)
    theta_motor: np.ndarray  # rad (true)
    theta_meas: np.ndarray  # rad (encoder)
    theta_dot_meas: np.ndarray  # rad/s (the PD's estimate)
    tau_meas: np.ndarray  # N m (spring-torque sensor)
    tau_ext: np.ndarray  # N m (the pushes)
    mode: np.ndarray | None = None  # payload mode per step (index into meta["payload_masses_kg"]); None: none


@dataclass(frozen=True)
class OdeRun:
    """One identification run: the trajectory, the dataset arrays (``arrays()``), the
    window mean |tau_ext| per sample (N m), the pushes, ``meta`` and ``plant`` (SI)."""

    traj: OdeTrajectory
    samples: dict
    tau_ext_abs: np.ndarray
    pushes: PushSchedule | None
    meta: dict
    plant: dict

    def arrays(self) -> dict:
        return dict(self.samples)


def _run_loop(plants: tuple, sensors: OdeSensors, ident: OdeIdentification, tau_push: np.ndarray,
              noise: np.ndarray, mode: np.ndarray) -> dict:
    """The 1 kHz loop: PD on the encoder (dirty-derivative velocity) -> torque loop on the
    measured spring torque -> motor; the plant ``plants[mode[i]]`` integrated by RK4 between
    control steps."""
    dt = 1.0 / ident.control_hz
    n = tau_push.shape[0]
    plant = plants[int(mode[0])]
    sub = max(p.stable_substeps(dt) for p in plants)
    h = dt / sub
    av = 1.0 - math.exp(-2.0 * math.pi * sensors.velocity_cutoff_hz * dt)
    ad = 1.0 - math.exp(-2.0 * math.pi * ident.derivative_cutoff_hz * dt)
    th0, _ = ident.reference(0.0)
    s = (th0 + plant.mgr * math.sin(th0) / plant.spring, 0.0, th0, 0.0)
    out = {k: np.empty(n) for k in ("theta", "theta_dot", "theta_motor", "theta_meas", "theta_dot_meas", "tau_meas")}
    th_prev, v_est, tau_prev, dtau = sensors.quantise(th0), 0.0, None, 0.0
    k_s, bias, umax = plant.spring, sensors.torque_bias, plant.torque_max
    for i in range(n):
        thm_q, th_q = sensors.quantise(s[0]), sensors.quantise(s[2])
        tau_s = k_s * (thm_q - th_q) + noise[i] + bias
        v_est += av * ((th_q - th_prev) / dt - v_est)
        th_prev = th_q
        dtau += ad * (((tau_s - tau_prev) / dt if tau_prev is not None else 0.0) - dtau)
        tau_prev = tau_s
        ref, vref = ident.reference(i * dt)
        tau_des = ident.pd_kp * (ref - th_q) + ident.pd_kd * (vref - v_est)
        u = min(max(tau_des + ident.torque_kp * (tau_des - tau_s) - ident.torque_kd * dtau, -umax), umax)
        for key, val in (("theta", s[2]), ("theta_dot", s[3]), ("theta_motor", s[0]), ("theta_meas", th_q),
                         ("theta_dot_meas", v_est), ("tau_meas", tau_s)):
            out[key][i] = val
        p = plants[mode[i]]
        for _ in range(sub):
            s = rk4_step(p, s, u, float(tau_push[i]), h)
        if not all(math.isfinite(x) for x in s):
            raise FloatingPointError(f"the ODE plant diverged at t = {i * dt:.3f} s")
    return out


def _samples(ident: OdeIdentification, loop: dict, tau_ext: np.ndarray, dt: float, mode: np.ndarray | None):
    """Dataset arrays at ``rate_hz``: Butterworth zero-phase low-pass of the encoder and the
    torque sensor, central differences for the derivatives, each sample at its window's
    centre; tau_ext the window's signed mean, labels from its mean |tau_ext|; with payloads
    ``mode`` at the centre, -1 where it changes within 1 / (2 cutoff) s (the filter's reach)."""
    per = int(round(ident.control_hz / ident.rate_hz))
    n_win = tau_ext.shape[0] // per
    b, a = butter(2, ident.filter_cutoff_hz, fs=ident.control_hz)
    th = filtfilt(b, a, loop["theta_meas"])
    thd = np.gradient(th, dt)
    thdd = np.gradient(thd, dt)
    tau = filtfilt(b, a, loop["tau_meas"])
    idx = np.arange(n_win) * per + per // 2
    win = tau_ext[: n_win * per].reshape(n_win, per)
    ext_abs = np.abs(win).mean(axis=1)
    lo, hi = LABEL_THRESHOLDS_NM
    label = np.where(ext_abs < lo, 0.0, np.where(ext_abs > hi, 1.0, -1.0))
    t = np.arange(tau_ext.shape[0]) * dt
    out = dict(t=t[idx], theta=th[idx], theta_dot=thd[idx], theta_ddot=thdd[idx], tau=tau[idx],
               tau_ext=win.mean(axis=1), label=label)
    if mode is not None:
        half = int(round(0.5 * ident.control_hz / ident.filter_cutoff_hz))
        changes = np.concatenate([[0], np.cumsum(np.diff(mode) != 0)])
        lo, hi = np.clip(idx - half, 0, len(mode) - 1), np.clip(idx + half, 0, len(mode) - 1)
        out["mode"] = np.where(changes[lo] == changes[hi], mode[idx], -1).astype(np.int64)
    return out, ext_abs


def simulate_identification(plant: OdePlant = OdePlant(), sensors: OdeSensors = OdeSensors(),
                            ident: OdeIdentification = OdeIdentification(), seed: int = 0,
                            payloads: OdePayloads | None = None) -> OdeRun:
    """Run the identification protocol on the ODE plant with seed ``seed`` (pushes, noise),
    with ``payloads`` changed on the load when given (``plant`` is the load without one)."""
    rng = np.random.default_rng([seed, 18])
    dt = 1.0 / ident.control_hz
    n = int(round(ident.duration * ident.control_hz))
    pushes = None if ident.pushes is None else PushSchedule.random(ident.duration, rng, **ident.pushes)
    t = np.arange(n) * dt
    tau_push = pushes.torque(t) if pushes is not None else np.zeros(n)
    noise = rng.normal(0.0, sensors.torque_noise, n) if sensors.torque_noise > 0 else np.zeros(n)
    plants = (plant,) if payloads is None else tuple(with_payload(plant, m) for m in payloads.masses)
    mode = None if payloads is None else payloads.mode_at(t)
    loop = _run_loop(plants, sensors, ident, tau_push, noise, np.zeros(n, np.int64) if mode is None else mode)
    samples, ext_abs = _samples(ident, loop, tau_push, dt, mode)
    traj = OdeTrajectory(t=t, dt=dt, tau_ext=tau_push, mode=mode, **loop)
    for a in (*samples.values(), ext_abs, *(getattr(traj, k) for k in loop), t, tau_push,
              *(() if mode is None else (mode,))):
        a.setflags(write=False)
    info = dict(mgr_Nm=plant.mgr, k_spring_Nm_per_rad=plant.spring, load_inertia_kgm2=plant.load_inertia,
                contact_radius_m=plant.contact_radius)
    meta = dict(source="sea-testbed ode_plant (independent of the MuJoCo rig)", seed=int(seed),
                rate_hz=ident.rate_hz, filter=f"butterworth order 2 zero-phase at {ident.filter_cutoff_hz:g} Hz, "
                "central differences", label_thresholds_Nm=dict(unperturbed=LABEL_THRESHOLDS_NM[0],
                                                                 perturbed=LABEL_THRESHOLDS_NM[1]),
                tau_ext="signed mean of the push torque over each sample window (N m)", plant=info,
                ode_plant=_as_json(plant), ode_sensors=asdict(sensors), ode_identification=_as_json(ident))
    if payloads is not None:
        meta.update(payload_masses_kg=list(payloads.masses), payload_switch_times_s=list(payloads.times),
                    payload_modes=[payloads.initial, *payloads.modes], payload_radius_m=PAYLOAD_RADIUS,
                    payload_mgr_Nm=[p.mgr for p in plants], payload_inertia_kgm2=[p.load_inertia for p in plants])
    return OdeRun(traj=traj, samples=samples, tau_ext_abs=ext_abs, pushes=pushes, meta=meta, plant=info)


def _as_json(obj) -> dict:
    d = asdict(obj)
    if "pushes" in d and d["pushes"] is not None:
        d["pushes"] = {k: (list(map(list, v)) if k == "shapes" else list(v) if isinstance(v, tuple) else v)
                       for k, v in d["pushes"].items()}
    return d


def scaled(plant: OdePlant, **scales) -> OdePlant:
    """``plant`` with its values multiplied: inertia (load), mgr, coulomb, load_dependence,
    stribeck_excess, stribeck_speed, viscous (the load's friction); unknown names refused."""
    f = plant.friction
    fk = {k: getattr(f, k) * scales.pop(k) for k in ("coulomb", "load_dependence", "stribeck_excess",
                                                     "stribeck_speed", "viscous") if k in scales}
    pk = {}
    if "inertia" in scales:
        pk["load_inertia"] = plant.load_inertia * scales.pop("inertia")
    if "mgr" in scales:
        pk["mgr"] = plant.mgr * scales.pop("mgr")
    if scales:
        raise ValueError(f"unknown plant scales {sorted(scales)}")
    return replace(plant, friction=replace(f, **fk), **pk)
