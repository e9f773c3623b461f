"""A rigid-body start for the K-mode learner: payload modes found by linear regression.

A payload changes the load's m g r, its inertia and (through the bearing load) its
dry friction, so in each mode the inverse dynamics of the 1-DOF load is, to the
sensor noise, linear in the rigid-body basis

    phi(x) = [1, sin theta, theta_dot, sgn theta_dot, theta_ddot, |sin theta| sgn theta_dot]

(x = [theta rad, theta_dot rad/s, theta_ddot rad/s^2, ...], the columns of
``learning.features``; the last term is the load-dependent Coulomb level of
docs/design.md section 2).  ``PhysicalModeEmissions`` is a sticky switching
regression on it for the SEM engine of ``learning.sem.engine``: K regressions with one
shared noise variance (tied, so that no mode can become a wide "garbage" mode that
takes the other modes' outliers; measured, untied variances cost 20-40 points of
mode accuracy on rig data), and with ``perturbed=True`` product states (mode k,
perturbed p) for samples a hand pushes.  A push is a smooth 0.3-1.5 s excursion, so
the perturbed emission is that of a time-correlated disturbance d_t (an AR(1) within
a push, ``sem.ar_disturbance_loglik``) on the residual r_kt = tau_t - beta_k' phi_t,
and the same for every mode (the mode is carried through a push by its sticky chain,
not re-decided by which mode's residual the push happens to shrink):

    p(tau_t | k, perturbed) = (1/K) sum_j p_AR(r_jt | r_j,0..t-1).

(``disturbance="white"``: the earlier N(r_kt; 0, v + sigma_d^2) of the disturbance
model of paper Sec. V, eq. (22).)

``physical_mode_labels`` starts it from a windowed estimate: the gravity gain of
[1, sin theta, sgn theta_dot] fitted over every window of ``span`` samples whose
sin theta spans at least 0.5, clustered into K groups by 1-D k-means (the modes
differ most in m g r), and runs the engine from there; with pushes, more rounds start
from the samples the best chain so far left unperturbed (windowed gains and the
pushes-off chains on them).  A GP model would fit the wrong partitions a linear one
cannot, which is why this comes first (docs/learning.md, "K modes on the rig").
"""
from __future__ import annotations

import math

import numpy as np

from ..rigid_body import V_SMOOTH as _V_SMOOTH
from ..rigid_body import rigid_body_basis
from ..robust import MAD_TO_STD
from .starts import kmeans_1d, random_segments

from . import engine as sem
from . import sampler

__all__ = ["PhysicalModeEmissions", "physical_basis", "physical_mode_labels",
           "standstill_weight", "SIGMA_D_FLOOR", "V_SMOOTH", "STANDSTILL_VARIANCE", "AR_COEF", "AR_STEP_SD",
           "DISTURBANCES", "MASKED_SPANS", "MASKED_ROUNDS", "AR_STEP_WEIGHTS", "SCREEN_ITER", "SCREEN_KEEP"]

#: N m: the least extra standard deviation of the perturbed state.
SIGMA_D_FLOOR = 0.05
#: N m: the least nominal standard deviation with a perturbed state.
NOISE_FLOOR = 0.02
#: The push's AR(1) per 20 Hz sample, d_t = a d_{t-1} + u_t: a push lasts 6-30 samples.
AR_COEF = 0.9
#: N m: the standard deviations of the AR(1)'s step u_t, a two-component mixture: a push
#: holds nearly still (0.03) or moves fast (0.3: 0.1-0.8 N m reached in 0.15-0.75 s);
#: one step sd of 0.2 missed pushes that mimic a payload for 1.4 s (seeds 200-212:
#: caught 92.3 % against 93.0 %, docs/learning.md).
AR_STEP_SD = (0.03, 0.3)
#: the mixture's weights of ``AR_STEP_SD``.
AR_STEP_WEIGHTS = (0.7, 0.3)
#: Perturbed emissions: "ar1" (time-correlated, the default) or "white" (extra noise sigma_d).
DISTURBANCES = ("ar1", "white")
#: The AR(1) perturbed emission's residual: "label", the residual under each sample's
#: current mode (one filter pass per SEM iteration), or "mixture", the mean of the K
#: filters on every mode's residual (K passes).
SHARED_RESIDUAL = "label"
#: samples: window spans of the second round's starts (gains on the samples the first
#: round left unperturbed; on seeds 200, 201, 203, 205 and 210 the windowed starts on all
#: samples were 44-76 % right with pushes on, 52-90 % with the true pushes left out).
MASKED_SPANS = (40, 80, 160)
#: second rounds, each from the best chain so far (seeds 200-212: 97.2 % with one, 97.0 %
#: with two; seed 400: 62 % with one, a wrong partition, 96 % with two).
MASKED_ROUNDS = 2


#: rad/s: the velocity scale of the smooth sign in the basis and of the standstill
#: variance (learning.rigid_body; the rig's Stribeck velocity is 0.1 rad/s).
V_SMOOTH = _V_SMOOTH
#: How much wider (in variance) the emission is at standstill, where the load sticks
#: and the spring torque lies anywhere in the friction band.
STANDSTILL_VARIANCE = 25.0


def physical_basis(X: np.ndarray) -> np.ndarray:
    """phi(x) of the module doc, (n, 6), from the first three feature columns
    (sgn theta_dot smoothed as tanh(theta_dot / V_SMOOTH)): ``learning.rigid_body``'s
    basis, the one the online mode estimator evaluates."""
    return rigid_body_basis(X[:, 0], X[:, 1], X[:, 2])


def standstill_weight(X: np.ndarray) -> np.ndarray:
    """Per-sample variance factor 1 + STANDSTILL_VARIANCE exp(-(theta_dot / 2 V_SMOOTH)^2)."""
    return 1.0 + STANDSTILL_VARIANCE * np.exp(-(X[:, 1] / (2 * V_SMOOTH)) ** 2)


class PhysicalModeEmissions:
    """K tied-variance regressions on ``physical_basis``, see module doc.  With
    ``perturbed`` the states are the pairs (mode k, perturbed p), s = p K + k: a
    perturbed sample keeps its mode; ``disturbance`` "ar1" emits it by the mode-shared
    AR(1) disturbance of the module doc (entered with variance sigma_d^2, the filter's
    stay ``pi_perturbed``), "white" with the extra variance sigma_d^2 (paper Sec. V,
    eq. (22)).  ``coef_`` (K, 6) in N m per basis unit, ``variance_`` (N m^2) and
    ``sigma_d`` (N m) after ``fit``."""

    def __init__(self, X, y, K: int, *, perturbed: bool = False, sigma_d: float = 0.2,
                 noise_floor: float | None = None, disturbance: str = "ar1",
                 pi_perturbed: float = 0.95, shared: str | None = None) -> None:
        if disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance must be one of {DISTURBANCES}, got {disturbance!r}")
        self.shared = SHARED_RESIDUAL if shared is None else shared
        if self.shared not in ("label", "mixture"):
            raise ValueError(f"shared must be 'label' or 'mixture', got {shared!r}")
        self.disturbance, self.pi_perturbed = disturbance, float(pi_perturbed)
        X = np.asarray(X, float)
        self.Phi, self.y, self.K = physical_basis(X), np.asarray(y, float), int(K)
        self.h = standstill_weight(X)  # variance factor; weighted least squares by 1/h
        self._sw = 1.0 / np.sqrt(self.h)
        self.perturbed = bool(perturbed)
        self.n_states = 2 * self.K if self.perturbed else self.K
        self.perturbed_state = None  # K perturbed states, not one: counted by the caller
        self.sigma_d = float(sigma_d)
        # N m: the nominal standard deviation's floor; with a perturbed state the state
        # would otherwise take the nominal tails and the variance shrink with them
        self.noise_floor = (NOISE_FLOOR if perturbed else 1e-6) if noise_floor is None else float(noise_floor)

    def fit(self, labels, iteration, rng):
        n, p = self.Phi.shape
        R = np.empty((n, self.K))
        coef, rss, used = [], 0.0, 0
        for k in range(self.K):
            m = labels == k  # the mode's unperturbed samples
            if np.count_nonzero(m) < p + 2:  # too few to fit: every unperturbed sample
                m = labels < self.K
            w = self._sw[m]
            beta = np.linalg.lstsq(self.Phi[m] * w[:, None], self.y[m] * w, rcond=None)[0]
            R[:, k] = self.y - self.Phi @ beta
            own = labels == k
            rss += float(np.sum(R[own, k] ** 2 / self.h[own]))
            used += int(np.count_nonzero(own))
            coef.append(beta)
        v = max(rss / max(used, 1), self.noise_floor ** 2)
        self.coef_, self.variance_ = np.array(coef), v
        var = v * self.h[:, None]
        ll = sem.gauss_loglik(R, var)
        if not self.perturbed:
            return ll
        pert = labels >= self.K
        if np.any(pert):  # moment estimate of the extra variance on the perturbed samples
            r2 = R[pert, labels[pert] - self.K] ** 2
            self.sigma_d = max(math.sqrt(max(float(np.mean(r2 - var[pert, 0])), 0.0)), SIGMA_D_FLOOR)
        if self.disturbance == "white":
            return np.column_stack([ll, sem.gauss_loglik(R, var + self.sigma_d ** 2)])
        return np.column_stack([ll, self._ar_loglik(R, var[:, 0], labels % self.K)])

    def _ar_loglik(self, R: np.ndarray, var: np.ndarray, modes: np.ndarray) -> np.ndarray:
        """(n, K): the perturbed emission of every mode (module doc): of the residual
        under each sample's current mode (``shared="label"``) or log (1/K) sum_j
        p_AR(r_jt | past) (``"mixture"``)."""
        def ar(r):
            return sem.ar_disturbance_loglik(r, var, self.sigma_d ** 2, AR_COEF, np.square(AR_STEP_SD),
                                             self.pi_perturbed, AR_STEP_WEIGHTS)
        if self.shared == "label":
            shared = ar(R[np.arange(len(modes)), modes])
        else:
            P = np.column_stack([ar(R[:, j]) for j in range(self.K)])
            top = P.max(axis=1, keepdims=True)
            shared = top[:, 0] + np.log(np.mean(np.exp(P - top), axis=1))
        return np.repeat(shared[:, None], self.K, axis=1)

    def accept(self, labels) -> bool:
        return True

    def parameters(self) -> dict:
        return {"hyperparameters": (), "sigma_d": self.sigma_d if self.perturbed else None}


def _window_gains(X: np.ndarray, y: np.ndarray, span: int) -> np.ndarray:
    """Gravity gain (N m) of [1, sin theta, sgn theta_dot] over the window centred on
    each sample; NaN where sin theta spans less than 0.5 there.  The windows [c - span/2,
    c + span/2) clipped to the record are fitted all at once per length
    (``_huber_fits``; one length inside the record, one per clipped length at its ends)."""
    n, half = len(y), span // 2
    s, g = np.sin(X[:, 0]), np.sign(X[:, 1])
    lo, hi = np.maximum(np.arange(n) - half, 0), np.minimum(np.arange(n) + half, n)
    out = np.full(n, np.nan)
    for L in np.unique(hi - lo):
        c = np.flatnonzero(hi - lo == L)
        idx = lo[c, None] + np.arange(L)[None, :]
        sw = s[idx]
        c, idx = c[np.ptp(sw, axis=1) >= 0.5], idx[np.ptp(sw, axis=1) >= 0.5]
        if len(c):
            A = np.stack([np.ones(idx.shape), s[idx], g[idx]], axis=2)
            out[c] = _huber_fits(A, y[idx])[:, 1]
    return out


def _huber_fits(A: np.ndarray, y: np.ndarray, c: float = 1.345, n_iter: int = 8) -> np.ndarray:
    """``_huber_fit`` of many windows of one length at once: A (W, L, p), y (W, L);
    returns beta (W, p) (normal equations per window, batched)."""
    def solve(w):
        Aw = A * w[:, :, None]
        G = np.einsum("wlp,wlq->wpq", Aw, A) + 1e-12 * np.eye(A.shape[2])
        return np.linalg.solve(G, np.einsum("wlp,wl->wp", Aw, y)[:, :, None])[:, :, 0]

    beta = solve(np.ones(y.shape))
    for _ in range(n_iter):
        r = y - np.einsum("wlp,wp->wl", A, beta)
        dev = np.abs(r - np.median(r, axis=1, keepdims=True))
        scale = np.maximum(MAD_TO_STD * np.median(dev, axis=1, keepdims=True), 1e-6)
        beta = solve(np.minimum(1.0, c * scale / np.maximum(np.abs(r), 1e-12)))
    return beta


def _huber_fit(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Huber M-estimate of y ~ A beta by iteratively reweighted least squares (Huber
    1964; c = 1.345 robust standard deviations, 95 % efficiency), so that a push in a
    window does not move its gravity gain."""
    return _huber_fits(A[None], y[None])[0]


def _windowed_start(X, y, K: int, span: int) -> np.ndarray:
    """Labels from the k-means of the windowed gravity gains (gaps: the nearest)."""

    n = len(y)
    gains = _window_gains(X, y, span)
    ok = np.flatnonzero(np.isfinite(gains))
    if len(ok) < K:
        return np.minimum((np.arange(n) * K) // n, K - 1)
    labels = np.zeros(n, dtype=np.int64)
    labels[ok] = kmeans_1d(gains[ok], K)
    gaps = np.flatnonzero(~np.isfinite(gains))
    labels[gaps] = labels[ok[np.clip(np.searchsorted(ok, gaps), 0, len(ok) - 1)]]
    return labels


def _perturbed_start(X, y, K: int, modes: np.ndarray, threshold: float = 3.0) -> np.ndarray:
    """Product-state start: a sample whose residual under its mode's Huber fit exceeds
    ``threshold`` robust standard deviations is perturbed (state K + mode)."""
    Phi = physical_basis(X)
    r = np.empty(len(y))
    for k in range(K):
        m = modes == k
        if np.count_nonzero(m) > Phi.shape[1] + 2:
            r[m] = y[m] - Phi[m] @ _huber_fit(Phi[m], y[m])
        else:
            r[m] = 0.0
    scale = max(MAD_TO_STD * float(np.median(np.abs(r))), 1e-6)
    return np.where(np.abs(r) > threshold * scale, modes + K, modes).astype(np.int64)


def physical_mode_labels(X, y, K: int, *, pi: float, rng: np.random.Generator, perturbed: bool = False,
                         pi_perturbed: float = 0.95, span: int = 40, n_iter: int = 30, burn_in: int = 20,
                         n_restarts: int = 4, disturbance: str = "ar1", masked_spans: tuple = MASKED_SPANS,
                         masked_rounds: int = MASKED_ROUNDS) -> tuple[np.ndarray, np.ndarray, PhysicalModeEmissions]:
    """Labels (n,) and membership (n, S) of the kept chain of ``PhysicalModeEmissions``
    on the engine, and its emissions.  S = K states (modes), or with ``perturbed`` S =
    2K product states s = p K + k (mode k, perturbed p) under two independent sticky
    chains, ``pi`` for the mode and ``pi_perturbed`` for the perturbation
    (``sampler.product_transition``), the perturbed emission by ``disturbance``.  Chains start
    from the windowed (Huber) starts at span / 2, span and 2 span samples and
    ``n_restarts`` random time segments; with ``perturbed``, ``masked_rounds`` more
    rounds start from the samples the best chain so far left unperturbed (its pushes kept):
    windowed starts at ``masked_spans`` and the pushes-off chains' labels on them
    (``_masked_starts``).  The best of all by the engine's rule
    (``sem.best_chain``); labels the argmax of its post-burn-in membership; modes ordered
    by ascending gravity gain (the lightest payload first)."""

    X, y = np.asarray(X, float), np.asarray(y, float)
    if K == 1 and not perturbed:  # one regression: nothing to sample
        model = PhysicalModeEmissions(X, y, 1)
        model.fit(np.zeros(len(y), dtype=np.int64), 0, rng)
        return np.zeros(len(y), dtype=np.int64), np.ones((len(y), 1)), model
    n_restarts = n_restarts if K > 1 else 0  # one mode: the random segments are all one start
    seg = max(span // 8, 1)
    # windowed starts at half, once and twice the span: which window separates best
    # depends on how the changes fall in the sweeps (seed 404: 61 % at 40, 87 % at 80)
    spans = (max(span // 2, 8), span, 2 * span)
    starts = [_windowed_start(X, y, K, w) for w in spans]
    starts += [random_segments(len(y), K, seg, rng) for _ in range(int(n_restarts))]
    if perturbed:
        starts = [_perturbed_start(X, y, K, s) for s in starts]
        prior = sampler.product_transition(pi, K, pi_perturbed, 2) if K > 1 else float(pi_perturbed)
    else:
        prior = pi
    named = [("physical" if i < len(spans) else "restart", s) for i, s in enumerate(starts)]

    def make(chain):
        return PhysicalModeEmissions(X, y, K, perturbed=perturbed, disturbance=disturbance,
                                     pi_perturbed=pi_perturbed)

    settings = dict(n_iter=n_iter, burn_in=burn_in, pi=prior, rng=rng)
    results = _screened_chains(named, make, **settings)
    for _ in range(int(masked_rounds) if perturbed and masked_spans else 0):
        pushed = results[sem.best_chain(results)].membership[:, K:].sum(axis=1) > 0.5
        results += _screened_chains(_masked_starts(X, y, K, pushed, masked_spans, pi=pi, rng=rng), make,
                                    **settings)
    return _ordered(results[sem.best_chain(results)], K, perturbed, n_iter, rng)


#: iterations every start runs before only the ``SCREEN_KEEP`` best (by their objective
#: over the last two) run on to ``n_iter``: most starts fall into the same or a worse
#: partition within a few iterations (bench_kmodes: 2.2x fewer fits with pushes).
SCREEN_ITER = 6
#: chains of a round that run on after the screening iterations.
SCREEN_KEEP = 2


def _screened_chains(named, make, *, n_iter: int, burn_in: int, pi, rng) -> list:
    """``sem.run_chains`` of ``named`` for ``SCREEN_ITER`` iterations, then the
    ``SCREEN_KEEP`` best continued from their last labels (a new model each, refitted on
    them) for the remaining ``n_iter - SCREEN_ITER``: the same number of iterations and
    post-burn-in draws for the chains that can win."""
    screen = min(SCREEN_ITER, int(burn_in))
    if screen < 2:
        return sem.run_chains(named, make, n_iter=n_iter, burn_in=burn_in, pi=pi, rng=rng)
    short = sem.run_chains(named, make, n_iter=screen, burn_in=screen - 2, pi=pi, rng=rng)
    best = np.argsort([-r.objective for r in short], kind="stable")[:SCREEN_KEEP]
    return [sem.run_chain(make(short[i].chain), short[i].labels, chain=short[i].chain, init=short[i].init,
                          n_iter=n_iter - screen, burn_in=burn_in - screen, pi=pi, rng=rng) for i in best]


def _masked_starts(X, y, K: int, pushed: np.ndarray, spans, *, pi: float, rng: np.random.Generator) -> list:
    """Later rounds' starts on the samples not ``pushed``: ("masked", windowed starts at
    ``spans``) and ("masked-modes", the pushes-off chains of ``physical_mode_labels`` on
    those samples); a gap takes the next kept sample's mode, the ``pushed`` samples
    their mode's perturbed state."""
    keep = np.flatnonzero(~pushed)
    if len(keep) < 2 * K:
        return []
    near = np.clip(np.searchsorted(keep, np.arange(len(y))), 0, len(keep) - 1)
    found = [("masked", _windowed_start(X[keep], y[keep], K, w)) for w in spans]
    found.append(("masked-modes", physical_mode_labels(X[keep], y[keep], K, pi=pi, rng=rng)[0]))
    return [(name, np.where(pushed, modes[near] + K, modes[near]).astype(np.int64)) for name, modes in found]


def _ordered(res, K: int, perturbed: bool, n_iter: int, rng):
    """(labels, membership, model) of a chain result, the model refitted on its final
    labels and the modes ordered by ascending gravity gain."""
    model = res.model
    model.fit(np.argmax(res.membership, axis=1), n_iter, rng)  # the parameters of the final labels
    order = np.argsort(model.coef_[:, 1], kind="stable")  # order[new] = old
    if perturbed:
        order = np.concatenate([order, order + K])
    model.coef_ = model.coef_[order[:K]]
    membership = res.membership[:, order]
    return np.argmax(membership, axis=1), membership, model
