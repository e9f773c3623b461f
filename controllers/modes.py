"""Online mode estimation over K learned models, and a feedforward that follows it.

A robot that picks up payloads has one quasi-static load model per mode k (paper
Sec. IV: K modes, each with its own GP; exported per mode as a feedforward table).
The load side obeys

    tau + tau_ext = J_k theta_ddot + p_k(theta) + friction_k(theta, theta_dot),

tau the measured spring torque and tau_ext the contact-site torque (N m; sign checked
on the rig: a probe driving the load up at +0.5 rad/s reads tau + tau_ext - m g r sin
theta = +0.107 N m, the dry friction it overcomes, docs/modes.md).  The learned model
m_k(theta, theta_dot) is the quasi-static part (theta_ddot = 0), so the residual of
mode k is

    r_k = tau + tau_ext - m_k(theta, theta_dot) - J_k theta_ddot      (N m).

``ModeEstimator`` runs the forward filter of the K-state sticky hidden Markov chain of
``learning.sem.engine`` (paper Sec. IV-B, eq. (16): p(w_t | w_{t-1}) = pi if equal else
(1 - pi)/(K - 1), p(w_0) = 1/K) on Gaussian emissions r_k ~ N(0, sigma_k^2) of the
window-mean residual (paper Sec. IV-A, eqs. (8)-(9) with the GP's mean as the model).
Per control step ``observe`` only adds to running sums; every ``decimation`` steps
one filter update (a few dozen float operations for K = 3) evaluates the K models at
the window's mean state.  With the default decimation of 10 at the 1 kHz control rate
the filter runs at 100 Hz.  Defaults and the measurements behind them:
docs/modes.md.

``SwitchingFeedforward`` is a feedforward (``controllers.feedforward`` protocol) that
uses the MAP mode's model, or the posterior-weighted blend, and feeds the estimator
from ``observe_port`` (which ``testbed.run`` calls before each control step).

numpy and math only; no MuJoCo, no learning package.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import FeatureMismatchError, GainError, UnknownFeedforwardError
from .feedforward import _finite

__all__ = [
    "DEFAULT_DECIMATION",
    "DEFAULT_MIN_SPEED",
    "DEFAULT_PI",
    "DEFAULT_SIGMA_FLOOR",
    "SWITCHING_RULES",
    "ModeEstimator",
    "ModeHistory",
    "StorageJumps",
    "SwitchingFeedforward",
    "filter_update",
]

#: Probability of staying in the same mode from one filter update to the next (at the
#: default 100 Hz: an expected dwell of 1 / (1 - pi) = 1000 updates = 10 s).  Measured
#: on 40 min of emulated payload switching on the rig (docs/modes.md): with a 0.03 N m
#: model error and sigma 0.05 N m, pi = 0.99 / 0.999 / 0.9999 gave 9.5 / 2.4 / 0.03
#: false switches per minute; with the 0.08 N m sigma floor 0.999 gave none.
DEFAULT_PI = 0.999
#: Control steps per filter update (10 at 1 kHz: 100 Hz); docs/modes.md.
DEFAULT_DECIMATION = 10
#: Lower bound on each mode's emission sigma (N m).  The exact model's window-mean
#: residual on the rig is only 0.0076 N m RMS, but a learned model's own error does
#: not average out: with a 0.03 N m model error, sigma 0.03 / 0.05 / 0.08 N m gave
#: 13.6 / 2.4 / 0 false switches per minute at a median latency of 13 / 16 / 22 ms
#: (docs/modes.md).
DEFAULT_SIGMA_FLOOR = 0.08
#: rad/s: a window whose mean |theta_dot| is below this carries no mode evidence (the
#: filter only predicts).  At rest the dry friction is anywhere in its static band
#: (+-1.3 f_c, up to 0.2 N m on the rig, more than half the 0.29 N m gap between
#: payload modes), so a quasi-static model cannot tell a payload from stiction; 0.1
#: rad/s is the rig's Stribeck velocity (docs/design.md section 2), measured in
#: docs/modes.md: without the gate every probe reversal was a false switch.
DEFAULT_MIN_SPEED = 0.1
#: ``SwitchingFeedforward`` rules.
SWITCHING_RULES = ("map", "blend")


def filter_update(posterior: Sequence[float], loglik: Sequence[float], pi: float) -> list[float]:
    """One step of the sticky K-state forward filter (paper Sec. IV-B, eq. (16)).

    ``posterior``: p(w_{t-1} | y_0..t-1) (sums to 1; uniform 1/K before the first
    sample gives p(w_0) = 1/K); ``loglik``: log p(y_t | w_t = k) (nats, any common
    offset); returns p(w_t | y_0..t) as a list.  Prediction in the probability domain
    is exact and bounded below, sum_j A_kj p_j = q + (pi - q) p_k >= q = (1 - pi)/(K - 1),
    so its log is finite; the correction is done in the log domain with the maximum
    subtracted, so no emission can underflow the whole vector.
    """
    K = len(posterior)
    q = (1.0 - pi) / (K - 1)
    gain = pi - q
    log_a = [math.log(q + gain * p) + ll for p, ll in zip(posterior, loglik)]
    top = max(log_a)
    a = [math.exp(v - top) for v in log_a]
    s = math.fsum(a)
    return [v / s for v in a]


@dataclass(frozen=True)
class ModeHistory:
    """The decimated record of a ``ModeEstimator`` run (read-only arrays).

    t : (n,) s, time of each update (the last sample of its window, counted from the
        first observed sample);  posterior : (n, K) p(w_t = k | data so far);
    mode : (n,) int, the MAP mode after each update;  residual : (n, K) N m, the
    window-mean residual r_k the update used (NaN where a window was rejected);
    gated : (n,) bool, True where the update was prediction only (below ``min_speed``,
    or a rejected window).
    """

    t: np.ndarray
    posterior: np.ndarray
    mode: np.ndarray
    residual: np.ndarray
    gated: np.ndarray

    def switch_times(self) -> np.ndarray:
        """Times (s) of the updates at which the MAP mode changed."""
        return self.t[1:][np.diff(self.mode) != 0]


def _check_models(models) -> list:
    models = list(models)
    if len(models) < 2:
        raise FeatureMismatchError(f"mode estimation needs K >= 2 models, got {len(models)}; "
                                   "pass one model m_k(theta, theta_dot) -> N m per mode")
    for k, m in enumerate(models):
        if not callable(m):
            raise FeatureMismatchError(f"model {k} is a {type(m).__name__}, not a callable "
                                       "m(theta rad, theta_dot rad/s) -> N m; pass feedforwards or tables")
    return models


def _per_mode(value, K: int, what: str, *, positive: bool) -> list[float]:
    """A scalar broadcast to K modes, or a length-K sequence, as finite floats."""
    values = [value] * K if np.ndim(value) == 0 else list(value)
    if len(values) != K:
        raise FeatureMismatchError(f"{what} has {len(values)} entries for K = {K} models; "
                                   f"give one value or one per model")
    out = [_finite(v, what) for v in values]
    if positive and not all(v > 0 for v in out):
        raise GainError(f"{what} must be > 0 for every mode, got {out}; use the residual's "
                        "standard deviation in N m")
    if not positive and not all(v >= 0 for v in out):
        raise GainError(f"{what} must be >= 0 for every mode, got {out}")
    return out


class ModeEstimator:
    """Forward filter over K load models at a decimated rate (module docstring).

    Parameters (units)
    ------------------
    models : K >= 2 callables m_k(theta rad, theta_dot rad/s) -> N m, the quasi-static
        load torque of mode k (feedforwards, ``TabulatedFeedforward``, any function).
    sigma : N m, the standard deviation of mode k's window-mean residual (one value or
        K); each is raised to at least ``sigma_floor`` (N m).
    inertia : None, or kg m^2 (one value or K): J_k, so that J_k theta_ddot is taken
        off the residual, theta_ddot from the window-to-window change of the mean
        velocity.  None: quasi-static residual (the inertial term is common noise).
    pi : the sticky prior's stay probability per update, in (1/K, 1).
    decimation : control steps per update (10 at 1 kHz: 100 Hz updates).
    min_speed : rad/s; a window with mean |theta_dot| below it is a prediction-only
        update (no emission: static friction hides the mode), counted in ``n_gated``.
    dt : s, the control period (times of the record; theta_ddot).

    ``observe(theta, theta_dot, tau_meas, tau_ext)`` once per control step;
    ``posterior`` (tuple, K), ``mode`` (int, MAP), ``n_updates``; ``history()`` the
    decimated record; ``reset()`` back to the uniform p(w_0) = 1/K.  A window whose
    mean state or residual is not finite (a NaN sensor reading) is skipped and counted in
    ``n_rejected``: the posterior is kept, never poisoned.
    """

    def __init__(self, models: Sequence[Callable[[float, float], float]], *, sigma,
                 inertia=None, pi: float = DEFAULT_PI, decimation: int = DEFAULT_DECIMATION,
                 sigma_floor: float = DEFAULT_SIGMA_FLOOR, min_speed: float = DEFAULT_MIN_SPEED,
                 dt: float = 1e-3) -> None:
        self.models = tuple(_check_models(models))
        K = self.K = len(self.models)
        self.sigma_floor = _finite(sigma_floor, "sigma_floor (N m)")
        if self.sigma_floor < 0:
            raise GainError(f"sigma_floor must be >= 0 N m, got {self.sigma_floor}")
        self.sigma = tuple(max(s, self.sigma_floor)
                           for s in _per_mode(sigma, K, "sigma (N m)", positive=True))
        self.inertia = None if inertia is None else tuple(_per_mode(inertia, K, "inertia (kg m^2)",
                                                                    positive=False))
        self.pi = _finite(pi, "pi")
        if not 1.0 / K < self.pi < 1.0:
            raise GainError(f"pi must lie in (1/K, 1) = ({1.0 / K:.4g}, 1) for K = {K} modes, got "
                            f"{self.pi}; it is the probability of staying in a mode per update "
                            f"(default {DEFAULT_PI})")
        if isinstance(decimation, bool) or not isinstance(decimation, (int, np.integer)) or decimation < 1:
            raise GainError(f"decimation must be a whole number of control steps >= 1, got {decimation!r}")
        self.decimation = int(decimation)
        self.min_speed = _finite(min_speed, "min_speed (rad/s)")
        if self.min_speed < 0:
            raise GainError(f"min_speed must be >= 0 rad/s (0: every window is evidence), got {self.min_speed}")
        self.dt = _finite(dt, "dt (s)")
        if self.dt <= 0:
            raise GainError(f"dt must be > 0 s (the control period), got {self.dt}")
        # emission constants: log N(r; 0, s^2) = -r^2 / (2 s^2) - log s - log(2 pi)/2
        self._half_prec = tuple(0.5 / (s * s) for s in self.sigma)
        self._log_sigma = tuple(math.log(s) for s in self.sigma)
        self.reset()

    def reset(self) -> None:
        """Uniform posterior p(w_0) = 1/K, empty sums, empty record."""
        self.posterior: tuple[float, ...] = (1.0 / self.K,) * self.K
        self.mode = 0
        self.n_updates = 0
        self.n_rejected = 0
        self.n_gated = 0
        self.n_observed = 0
        self._n = 0
        self._s_th = self._s_om = self._s_y = 0.0
        self._om_end: float | None = None   # mean velocity of the previous window (rad/s)
        self._log_t: list[float] = []
        self._log_p: list[tuple[float, ...]] = []
        self._log_r: list[tuple[float, ...]] = []
        self._log_g: list[bool] = []

    def observe(self, theta: float, theta_dot: float, tau_meas: float, tau_ext: float) -> None:
        """One control step's measurements (rad, rad/s, N m, N m); every ``decimation``
        calls one filter update.  Per call: three additions and a count."""
        self._s_th += theta
        self._s_om += theta_dot
        self._s_y += tau_meas + tau_ext
        self._n += 1
        if self._n == self.decimation:
            self._update()

    def _residuals(self, theta: float, theta_dot: float, y: float) -> list[float]:
        """r_k = y - m_k(theta, theta_dot) - J_k theta_ddot (N m) at the window means."""
        r = [y - m(theta, theta_dot) for m in self.models]
        if self.inertia is not None:
            if self._om_end is not None:
                # window-to-window difference of the mean velocity, centred on the boundary
                acc = (theta_dot - self._om_end) / (self.decimation * self.dt)
                r = [rk - J * acc for rk, J in zip(r, self.inertia)]
            self._om_end = theta_dot
        return r

    def _update(self) -> None:
        n = self._n
        theta, theta_dot, y = self._s_th / n, self._s_om / n, self._s_y / n
        self.n_observed += n
        self._n = 0
        self._s_th = self._s_om = self._s_y = 0.0
        t = (self.n_observed - 1) * self.dt
        # a NaN reading is refused before the models see it (a table cannot index NaN)
        finite = math.isfinite(theta) and math.isfinite(theta_dot) and math.isfinite(y)
        r = self._residuals(theta, theta_dot, y) if finite else None
        if r is None or not all(math.isfinite(v) for v in r):
            self.n_rejected += 1
            self._om_end = None
            self._log_t.append(t)
            self._log_p.append(self.posterior)
            self._log_r.append((math.nan,) * self.K)
            self._log_g.append(True)
            return
        gated = abs(theta_dot) < self.min_speed
        if gated:
            # stiction hides the mode: prediction only (eq. (16) with a flat emission)
            self.n_gated += 1
            ll = [0.0] * self.K
        else:
            # Gaussian emissions of the window-mean residual (Sec. IV-A, eqs. (8)-(9))
            ll = [-rk * rk * h - ls for rk, h, ls in zip(r, self._half_prec, self._log_sigma)]
        post = filter_update(self.posterior, ll, self.pi)  # eq. (16)
        self.posterior = tuple(post)
        self.mode = max(range(self.K), key=post.__getitem__)
        self.n_updates += 1
        self._log_t.append(t)
        self._log_p.append(self.posterior)
        self._log_r.append(tuple(r))
        self._log_g.append(gated)

    def history(self) -> ModeHistory:
        """The decimated record so far (read-only arrays); see ``ModeHistory``."""
        K = self.K
        t = np.array(self._log_t, dtype=float)
        p = np.array(self._log_p, dtype=float).reshape(-1, K)
        r = np.array(self._log_r, dtype=float).reshape(-1, K)
        mode = np.argmax(p, axis=1) if len(p) else np.zeros(0, dtype=int)
        gated = np.array(self._log_g, dtype=bool)
        for a in (t, p, r, mode, gated):
            a.setflags(write=False)
        return ModeHistory(t, p, mode, r, gated)

    def __repr__(self) -> str:
        return (f"ModeEstimator(K={self.K}, sigma={self.sigma} N m, pi={self.pi}, "
                f"decimation={self.decimation}, inertia={self.inertia})")


@dataclass(frozen=True)
class StorageJumps:
    """Changes of the feedforward's potential caused by mode switches (read-only arrays).

    call : (n,) int, index of the ``SwitchingFeedforward`` call at which the change took
    effect;  theta : (n,) rad there;  old, new : (n,) int, MAP modes before and after
    (for the blend rule: at every posterior update);  jump : (n,) J, U_new(theta) -
    U_old(theta), the step in the controller's storage (NaN without potentials).
    """

    call: np.ndarray
    theta: np.ndarray
    old: np.ndarray
    new: np.ndarray
    jump: np.ndarray

    @property
    def total(self) -> float:
        """Sum of the jumps, J (what switching added to the storage function)."""
        return float(np.sum(self.jump))


class SwitchingFeedforward:
    """A feedforward that follows a ``ModeEstimator``'s posterior over K feedforwards.

    ``rule="map"``: tau_ff = ff_k(theta, theta_dot) with k the MAP mode (exactly that
    model's torque); ``rule="blend"``: tau_ff = sum_k P(k) ff_k(theta, theta_dot), N m.
    ``observe_port(tau_meas, tau_ext, tau_des)`` (N m, called by ``testbed.run``
    before each control step) feeds the estimator with the measurements and the theta
    (rad), theta_dot (rad/s) of this feedforward's last call: the port values of step i
    pair with the state of step i - 1, a 1 ms offset (0.5 mrad at 0.5 rad/s, under
    1e-3 N m of gravity torque).

    ``position_part`` and ``potential`` are those of the current mode (the blend's
    weighted sums); ``potential_of(k)`` is mode k's.  The potential depends on the
    mode, so each switch (each posterior change, for the blend) steps the controller's
    storage function by U_new(theta) - U_old(theta) at the switch angle: energy the
    switch adds to (or takes from) the storage without any port work.  ``storage_jumps()``
    returns those steps (J) for a passivity check; ``storage_jump(theta, old, new)``
    evaluates one.  ``has_residual`` is True when any mode's model has a residual;
    ``split`` gives (p, r) for ``controllers.guard.EnergyTank``, which however keeps
    ``observe_port`` for itself: a tank around this feedforward must pass the port
    readings on, or the estimator never hears them.
    """

    def __init__(self, estimator: ModeEstimator, feedforwards: Sequence, *, rule: str = "map",
                 name: str = "switching", max_storage_step: float | None = None) -> None:
        if not isinstance(estimator, ModeEstimator):
            raise FeatureMismatchError("SwitchingFeedforward needs a ModeEstimator over the same K modes")
        ffs = tuple(feedforwards)
        if len(ffs) != estimator.K:
            raise FeatureMismatchError(f"{len(ffs)} feedforwards for an estimator over K = {estimator.K} "
                                       "modes; pass one feedforward per mode, in the estimator's order")
        for k, ff in enumerate(ffs):
            if not (callable(ff) and hasattr(ff, "position_part")):
                raise FeatureMismatchError(f"feedforward {k} has no position_part(theta); pass "
                                           "controllers.feedforward objects (or TabulatedFeedforward)")
        if rule not in SWITCHING_RULES:
            raise UnknownFeedforwardError(f"unknown switching rule {rule!r}; use one of "
                                          f"{', '.join(SWITCHING_RULES)}")
        self.estimator, self.feedforwards, self.rule, self.name = estimator, ffs, rule, str(name)
        if max_storage_step is not None and (rule != "map" or not math.isfinite(float(max_storage_step))
                                             or float(max_storage_step) < 0):
            raise GainError(f"max_storage_step must be a finite energy >= 0 J with rule 'map', got "
                            f"{max_storage_step!r} (rule {rule!r}); or None for switching at once")
        #: J: the most a switch may raise the controller's storage; a switch that would raise
        #: it more waits until it would not (the load near the angle where the potentials
        #: agree), so switching adds at most this per switch (None: switch at once).
        self.max_storage_step = None if max_storage_step is None else float(max_storage_step)
        self.n_deferred = 0
        self.has_residual = any(bool(getattr(ff, "has_residual", True)) for ff in ffs)
        self._potentials = tuple(getattr(ff, "potential", None) for ff in ffs)
        self.potential: Callable[[np.ndarray], np.ndarray] | None = (
            self._potential if all(p is not None for p in self._potentials) else None)
        self._observe = estimator.observe
        self.reset(estimator_too=False)

    def reset(self, estimator_too: bool = True) -> None:
        """Forget the last state, the switch log and the deferrals (and reset the estimator)."""
        self.n_deferred = 0
        if estimator_too:
            self.estimator.reset()
        self._theta: float | None = None
        self._theta_dot = 0.0
        self._calls = 0
        self._k = self.estimator.mode
        self._w = self.estimator.posterior
        self._seen = self.estimator.n_updates
        self._switches: list[tuple] = []      # (call, theta, old, new, w_old, w_new)

    @property
    def mode(self) -> int:
        """The estimator's MAP mode now."""
        return self.estimator.mode

    @property
    def posterior(self) -> tuple:
        """The estimator's posterior now (K)."""
        return self.estimator.posterior

    def observe_port(self, tau_meas: float, tau_ext: float, tau_des: float) -> None:
        """The loop's port measurements (N m); fed to the estimator with the last call's state."""
        if self._theta is not None:
            self._observe(self._theta, self._theta_dot, tau_meas, tau_ext)

    def __call__(self, theta: float, theta_dot: float) -> float:
        self._theta, self._theta_dot = theta, theta_dot
        self._calls += 1
        est = self.estimator
        if self.rule == "map":
            k = est.mode
            if k != self._k:
                if self.max_storage_step is not None and self.storage_jump(theta, self._k, k) > self.max_storage_step:
                    self.n_deferred += 1  # the switch waits: it would raise the storage too much
                    return self.feedforwards[self._k](theta, theta_dot)
                self._switches.append((self._calls - 1, theta, self._k, k, None, None))
                self._k = k
            return self.feedforwards[k](theta, theta_dot)
        w = est.posterior
        if est.n_updates != self._seen:
            self._switches.append((self._calls - 1, theta, self._k, est.mode, self._w, w))
            self._seen, self._k, self._w = est.n_updates, est.mode, w
        tau = 0.0
        for wk, ff in zip(w, self.feedforwards):
            tau += wk * ff(theta, theta_dot)
        return tau

    def split(self, theta: float, theta_dot: float) -> tuple[float, float]:
        """(p(theta), r(theta, theta_dot)) in N m of the current mode (blend: weighted), one
        call that counts as this step's feedforward call (``controllers.guard``'s fast path)."""
        tau = self(theta, theta_dot)
        p = self.position_part(theta)
        return p, tau - p

    def position_part(self, theta: float) -> float:
        """p(theta) of the current mode (blend: posterior-weighted), N m."""
        if self.rule == "map":
            return self.feedforwards[self._k].position_part(theta)
        return math.fsum(w * ff.position_part(theta) for w, ff in zip(self.estimator.posterior,
                                                                        self.feedforwards))

    def potential_of(self, k: int) -> Callable[[np.ndarray], np.ndarray] | None:
        """Mode k's potential (theta rad -> U J), or None if its feedforward has none."""
        if not 0 <= int(k) < len(self.feedforwards):
            raise FeatureMismatchError(f"mode {k} is not in 0..{len(self.feedforwards) - 1}")
        return self._potentials[int(k)]

    def _weights(self, mode_or_weights) -> np.ndarray:
        if np.ndim(mode_or_weights) == 0:
            w = np.zeros(len(self.feedforwards))
            w[int(mode_or_weights)] = 1.0
            return w
        return np.asarray(mode_or_weights, dtype=float)

    def _potential(self, theta: np.ndarray) -> np.ndarray:
        """U(theta) (J) of the current mode (blend: posterior-weighted)."""
        w = self._weights(self._k if self.rule == "map" else self.estimator.posterior)
        return self._weighted_potential(theta, w)

    def modes_in_use(self) -> np.ndarray:
        """The mode whose model each call so far used (map rule), (calls,) int."""
        out = np.empty(self._calls, dtype=np.int64)
        start, k = 0, self._switches[0][2] if self._switches else self._k
        for call, _, old, new, _, _ in self._switches:
            out[start:call] = old
            start, k = call, new
        out[start:] = k
        return out

    def _weighted_potential(self, theta, w: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta, dtype=float)
        out = np.zeros_like(theta)
        for wk, U in zip(w, self._potentials):
            if wk != 0.0:
                out = out + wk * np.asarray(U(theta), dtype=float)
        return out

    def storage_jump(self, theta: float, old, new) -> float:
        """U_new(theta) - U_old(theta) (J) for modes (int) or posterior weights (K)."""
        if self.potential is None:
            return math.nan
        th = np.array([float(theta)])
        return float(self._weighted_potential(th, self._weights(new) - self._weights(old))[0])

    def storage_jumps(self) -> StorageJumps:
        """Every switch so far with its storage jump (J); see ``StorageJumps``."""
        rows = self._switches
        jumps = [self.storage_jump(th, o if wo is None else wo, n if wn is None else wn)
                 for _, th, o, n, wo, wn in rows]
        arrays = (np.array([r[0] for r in rows], dtype=int), np.array([r[1] for r in rows], dtype=float),
                  np.array([r[2] for r in rows], dtype=int), np.array([r[3] for r in rows], dtype=int),
                  np.array(jumps, dtype=float))
        for a in arrays:
            a.setflags(write=False)
        return StorageJumps(*arrays)

    def __repr__(self) -> str:
        return f"SwitchingFeedforward({self.estimator!r}, rule={self.rule!r}, name={self.name!r})"
