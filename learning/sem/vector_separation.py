"""Perturbation separation on an n-joint rig: one label per sample, shared by the joints
(issue 21 item 3d; measurements in docs/arm.md section 10).

The 1-DOF model (``DisturbanceSEM``, paper Sec. V) in vector form.  Joint j's torque is
tau_j = f_j(x) + e_j on a nominal sample and f_j(x) + e_j + d_j on a perturbed one, with x
the joint state (every joint's q, q_dot, q_ddot and sgn q_dot: ``joint_features``), f_j
one GP per joint fitted on the nominal samples where joint j moves, e_j its predictive
noise (independent across joints), and d ~ N(0, Sigma_d) the hand's torque, a full n x n
covariance: a push at the tip loads the joints together, along J(q)^T of its direction,
so the disturbance's spread differs per direction.  Emissions are leave-window-out
(eq. (22) per joint, +-``window`` samples left out, so that a push does not explain
itself), the labels a sticky two-state chain (stay ``pi``) whose exact marginals come from
forward-backward (Rabiner 1989).

Where a joint is at standstill (|q_dot_j| below ``standstill_speed``) its torque is
anywhere in its friction band and says nothing of the label: its component is left out of
that sample's Gaussian (marginalised), as the 1-DOF standstill rule leaves the sample out.

Fitting is EM with hard labels between the M-step (the GPs on the nominal set, Sigma_d by
maximum likelihood on the perturbed residuals) and the exact E-step, until the labels stop
changing or ``max_iter`` (``converged_`` says which).  The start flags the samples whose
residual from a trimmed least-squares fit of the planar chain's rigid-body and friction basis
(``physics_basis``) exceeds ``c`` robust sigmas on any moving joint: a GP fitted on all
samples would bend through the pushes.  Departure from the paper's sampler: no
stochastic draws (the 2-joint model's E-step is exact and cheap).

Tuned on arm identification seeds 0-4, 5-14 looked at later (``scenarios.protocols.tuning.ARM_SEPARATION_SEEDS``): the
per-joint standstill rule (the all-joints rule kept 0.80-0.87 of the oracle's nominal
samples), ``window`` 10 (5 caught 0.79-0.81 on seeds 0-1, 15 no better), the rigid-body
start (a GP's residual start caught 0.74 on a planted run where this one catches 0.9 or
more), ``pi`` and ``c`` (docs/arm.md section 10).

``disturbance``: "white" (the above, the default), "ar" (the time-correlated walk of
``vector_ar`` as the perturbed emission in every E-step) or "ar-edges" (the white EM, then
each run of flags extended by the walk's flags that meet it, within ``ar_reach`` samples if
given).  On seeds 0-29 neither beat the white model's own kept / caught trade (docs/arm.md
section 10), so the default is white.
"""
from __future__ import annotations

import warnings

import numpy as np
from scipy.ndimage import binary_dilation
from scipy.ndimage import label as label_runs
from scipy.optimize import minimize

from ..baselines import sticky_marginals
from ..gp.leave_out import fit_on_subset, leave_window_out
from ..gp.regressor import GaussianProcess
from ..robust import robust_scale
from .mean_model import STANDSTILL_SPEED
from .vector_ar import vector_ar_loglik

__all__ = ["VectorSeparation", "VectorOracle", "joint_features", "physics_basis", "vector_loglik", "fit_disturbance_covariance",
           "WINDOW", "PI", "THRESHOLD_C", "MAX_ITER", "DISTURBANCES", "AR_COEF", "AR_STEPS", "AR_WEIGHTS"]

WINDOW = 10        # samples left out on each side (20 Hz: +-0.5 s)
PI = 0.95          # the chain's stay probability at 20 Hz (the 1-DOF default; 0.98 caught 0.939 on the tuning seeds)
THRESHOLD_C = 2.0  # robust sigmas of the start's band (2.5: kept 0.999, caught 0.947 at pi 0.98)
MAX_ITER = 15
HYPER_MAX_SAMPLES = 200  # hyperparameters on a seeded subset of at most this many (the SEM's chains take 100)
SIGMA_N_FLOOR = 0.02     # standardised, the SEM's default
#: the perturbed state's disturbance: white N(0, Sigma_d) ("white"), time-correlated
#: (``vector_ar``) in every E-step ("ar"), or white with the flags' runs extended by it ("ar-edges")
DISTURBANCES = ("white", "ar", "ar-edges")
AR_COEF = 0.9              # d_t = a d_{t-1} + u_t per 20 Hz sample (the 1-DOF walk model's a)
AR_STEPS = (0.1, 0.5)      # u_t's covariances as (step)^2 Sigma_d: a push holds, then moves fast
AR_WEIGHTS = (0.7, 0.3)    # their weights (the 1-DOF walk model's)


def joint_features(theta, theta_dot, theta_ddot) -> np.ndarray:
    """(N, 4 n) features from (N, n) columns: q (rad), q_dot (rad/s), q_ddot (rad/s^2), sgn q_dot."""
    q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float).T).T for a in (theta, theta_dot, theta_ddot))
    if not q.shape == qd.shape == qdd.shape:
        raise ValueError(f"theta, theta_dot and theta_ddot must have one shape (N, n); got {q.shape}, {qd.shape}, "
                         f"{qdd.shape}")
    return np.column_stack([q, qd, qdd, np.sign(qd)])


def vector_loglik(R: np.ndarray, V: np.ndarray, S: np.ndarray) -> np.ndarray:
    """log N(r_A; 0, diag(V_t)_A + S_AA) per sample t (N,), A the joints whose variance is
    finite (moving); 0 where no joint moves.  R, V (N, n), N m and N m^2; S (n, n)."""
    R, V, S = np.asarray(R, float), np.asarray(V, float), np.asarray(S, float)
    active = np.isfinite(V)
    out = np.zeros(R.shape[0])
    for pattern in {tuple(a) for a in active}:
        rows, A = np.all(active == pattern, axis=1), np.flatnonzero(pattern)
        if A.size == 0:
            continue
        r, v = R[np.ix_(rows, A)], V[np.ix_(rows, A)]
        L = np.linalg.cholesky(S[np.ix_(A, A)][None] + v[:, :, None] * np.eye(A.size)[None])
        z = np.linalg.solve(L, r[:, :, None])[:, :, 0]
        logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
        out[rows] = -0.5 * (A.size * np.log(2.0 * np.pi) + logdet + (z * z).sum(axis=1))
    return out


def fit_disturbance_covariance(R: np.ndarray, V: np.ndarray, scale) -> np.ndarray:
    """Sigma_d (n, n) maximising sum_t log N(r_t; 0, diag(V_t) + Sigma_d) over the rows
    given (the perturbed samples), as a Cholesky factor with a log diagonal (always
    positive definite); ``scale`` (n,) N m starts its diagonal."""
    n = R.shape[1]
    rows, cols = np.tril_indices(n)
    on_diag = rows == cols

    def unpack(p):
        L = np.zeros((n, n))
        L[rows, cols] = np.where(on_diag, np.exp(p), p)
        return L @ L.T

    p0 = np.where(on_diag, np.log(np.broadcast_to(np.asarray(scale, float), (n,))[rows]), 0.0)
    res = minimize(lambda p: -float(vector_loglik(R, V, unpack(p)).sum()), p0, method="L-BFGS-B")
    if not res.success:
        warnings.warn(f"Sigma_d's fit on {R.shape[0]} residuals stopped early ({res.message}); its last iterate is "
                      "used: check the perturbed samples' residuals", RuntimeWarning, stacklevel=2)
    return unpack(res.x)


def physics_basis(X: np.ndarray, n: int) -> np.ndarray:
    """(N, 5 n + 1) columns that span a planar serial chain's gravity load (sin and cos of
    each absolute link angle q_1 + .. + q_k), its inertial and viscous terms to first order
    (q_ddot, q_dot), Coulomb friction (sgn q_dot) and a constant (sensor bias)."""
    phi = np.cumsum(X[:, :n], axis=1)
    return np.column_stack([np.sin(phi), np.cos(phi), X[:, n:3 * n], X[:, 3 * n:4 * n], np.ones(X.shape[0])])


class VectorSeparation:
    """One label per sample for an n-joint rig's torques (module doc).

    ``fit(X, Y)``: X from ``joint_features`` (N, 4 n), Y = tau (N, n) N m, time-ordered.
    Fitted: ``membership_`` P(perturbed) (N,), ``labels_`` (membership > 1/2), ``score_``,
    ``sigma_d_`` (n, n) N m^2, ``gps_`` (one per joint), ``moving_`` (N, n), ``n_iter_``,
    ``converged_`` (the labels stopped changing before ``max_iter``).
    """

    def __init__(self, *, window: int = WINDOW, pi: float = PI, c: float = THRESHOLD_C, max_iter: int = MAX_ITER,
                 standstill_speed: float | None = STANDSTILL_SPEED, hyper_max_samples: int = HYPER_MAX_SAMPLES,
                 random_state: int = 0, disturbance: str = "white", ar_coef: float = AR_COEF,
                 ar_steps=AR_STEPS, ar_weights=AR_WEIGHTS, ar_direction: str = "forward",
                 ar_reach: int | None = None) -> None:
        self.window, self.pi, self.c, self.max_iter = window, pi, c, max_iter
        self.disturbance, self.ar_coef, self.ar_steps, self.ar_weights = disturbance, ar_coef, ar_steps, ar_weights
        self.ar_direction, self.ar_reach = ar_direction, ar_reach
        self.standstill_speed, self.hyper_max_samples, self.random_state = standstill_speed, hyper_max_samples, random_state

    def _check(self, X, Y):
        X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
        if Y.ndim != 2 or X.ndim != 2 or X.shape != (Y.shape[0], 4 * Y.shape[1]):
            raise ValueError(f"X must be joint_features(...) (N, 4 n) for Y = tau (N, n); got X {X.shape}, Y {Y.shape}")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
            raise ValueError("X and Y must be finite: drop or fill the samples with NaN or inf first")
        if not 0.5 < float(self.pi) < 1.0:
            raise ValueError(f"pi must lie in (0.5, 1), got {self.pi!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ValueError(f"max_iter must be an integer >= 1, got {self.max_iter!r}")
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance must be one of {DISTURBANCES}, got {self.disturbance!r}")
        n = Y.shape[1]
        speed = np.abs(X[:, n:2 * n])
        moving = speed > self.standstill_speed if self.standstill_speed is not None else np.ones_like(speed, bool)
        return X, Y, moving

    def _nominal_fit(self, X, Y, nominal, moving):
        """Leave-window-out mean and variance (N, n), inf where joint j is at standstill."""
        mu, var, gps = np.zeros_like(Y), np.full_like(Y, np.inf), []
        for j in range(Y.shape[1]):
            train = nominal & moving[:, j]
            if train.sum() < 2 * (2 * self.window + 1):
                raise ValueError(f"joint {j + 1} has {int(train.sum())} moving nominal samples; the separation needs "
                                 f"at least {2 * (2 * self.window + 1)}: record a longer run")

            def make(start, optimise):
                kw = dict(sigma_n_bounds=(SIGMA_N_FLOOR, 10.0))
                kw.update(start.as_kwargs() if start is not None else {})
                return GaussianProcess(**kw) if optimise else GaussianProcess(**kw, optimizer=None)
            gp = fit_on_subset(make, X[train], Y[train, j], None, True, int(self.hyper_max_samples),
                               np.random.default_rng(self.random_state + j))
            m, v = leave_window_out(gp, X, train, int(self.window))
            mu[:, j], var[:, j] = m, np.where(moving[:, j], v, np.inf)
            gps.append(gp)
        return np.where(moving, Y - mu, 0.0), var, gps

    def _e_step(self, R, var, nominal, moving, perturbed=None):
        """Sigma_d on the current perturbed set (``perturbed``, or every moving sample not
        nominal), then the chain's exact marginals."""
        pert = moving.any(axis=1) & (~nominal if perturbed is None else perturbed)
        scale = np.array([max(robust_scale(R[moving[:, j], j]), 1e-6) for j in range(R.shape[1])])
        S = fit_disturbance_covariance(R[pert], var[pert], 3.0 * scale) if pert.sum() > R.shape[1] \
            else np.diag((3.0 * scale) ** 2)
        lp = vector_loglik(R, var, S) if self.disturbance != "ar" else self._ar_loglik(R, var, S)
        ll = np.column_stack([vector_loglik(R, var, np.zeros_like(S)), lp])
        return sticky_marginals(ll, float(self.pi))[:, 1], S

    def _ar_loglik(self, R, var, S):
        """The time-correlated disturbance's log p(r_t | perturbed, ...) (``vector_ar``):
        Sigma_d enters a push, the steps within it are fractions of it (``ar_steps``)."""
        Qs = [float(c) ** 2 * S for c in self.ar_steps]
        return vector_ar_loglik(R, var, S, self.ar_coef, Qs, float(self.pi), self.ar_weights, self.ar_direction)

    def _edges(self, R, var, S, membership):
        """"ar-edges": the white model's flags, each run of them extended by the
        time-correlated model's: a run that the latter flags is kept only where it meets a
        run the white model flagged, so a smooth nominal misfit (which the walk explains
        too) opens no push of its own."""
        ll = np.column_stack([vector_loglik(R, var, np.zeros_like(S)), self._ar_loglik(R, var, S)])
        ar = sticky_marginals(ll, float(self.pi))[:, 1]
        runs, n_runs = label_runs(ar > 0.5)
        meets = np.zeros(n_runs + 1, bool)
        meets[np.unique(runs[membership > 0.5])] = True
        meets[0] = False  # run 0: the samples the walk leaves nominal
        near = meets[runs]
        if self.ar_reach is not None:  # and at most ar_reach samples beyond the white flags
            near &= binary_dilation(membership > 0.5, iterations=int(self.ar_reach)) if self.ar_reach > 0 \
                else membership > 0.5
        return np.where(near, np.maximum(membership, ar), membership)

    def _start(self, X, Y, moving, label):
        """The nominal set to begin from: the truth (the oracle), or the samples whose
        residual from a trimmed least-squares fit of a planar chain's rigid-body and
        friction basis (``physics_basis``) is under ``c`` robust sigmas on every moving
        joint.  A GP on all samples would bend through the pushes; the basis cannot."""
        if label is not None:
            return label == 0
        B, n = physics_basis(X, Y.shape[1]), Y.shape[1]
        keep = moving.copy()
        for _ in range(3):  # trimmed least squares: refit on the samples inside the band
            R = np.zeros_like(Y)
            for j in range(n):
                coef = np.linalg.lstsq(B[keep[:, j]], Y[keep[:, j], j], rcond=None)[0]
                R[:, j] = Y[:, j] - B @ coef
            s = np.array([max(robust_scale(R[moving[:, j], j]), 1e-12) for j in range(n)])
            keep = moving & ~np.any(moving & (np.abs(R / s) > self.c), axis=1)[:, None]
        return ~np.any(moving & (np.abs(R / s) > self.c), axis=1)

    def fit(self, X, Y, label=None) -> "VectorSeparation":
        """Fit to time-ordered samples (class doc); ``label`` (N,) given: its nominal set
        (label 0) is used once, with no iteration (``VectorOracle``).  Returns self."""
        X, Y, moving = self._check(X, Y)
        label = None if label is None else np.asarray(label)
        nominal = self._start(X, Y, moving, label)
        for it in range(1 if label is not None else int(self.max_iter)):
            R, var, gps = self._nominal_fit(X, Y, nominal, moving)
            membership, S = self._e_step(R, var, nominal, moving, None if label is None else label == 1)
            new = membership <= 0.5
            changed = bool(np.any(new != nominal))
            nominal = new
            if not changed:
                break
        if self.disturbance == "ar-edges":
            membership = self._edges(R, var, S, membership)
        self.membership_, self.score_, self.sigma_d_, self.gps_ = membership, membership, S, gps
        self.labels_ = (membership > 0.5).astype(np.int8)
        # at convergence every attribute belongs to one fixed point; stopped at max_iter, the
        # labels are the last E-step's and the GPs, residuals and sigma_d those it was computed from
        self.moving_, self.n_iter_, self.residuals_, self.converged_ = moving, it + 1, R, not changed
        self.variance_ = var
        return self


class VectorOracle(VectorSeparation):
    """The same model told the true nominal set: ``fit(X, Y, label)`` with the ground-truth
    labels (0 unperturbed, 1 perturbed, -1 ambiguous): GPs on the label-0 samples, Sigma_d on
    the label-1 ones (label -1 is in neither fit and gets the chain's label), the exact marginals once (the 1-DOF ``OracleBaseline`` in vector form)."""

    def fit(self, X, Y, label=None) -> "VectorOracle":
        label = None if label is None else np.asarray(label)
        if label is None or label.shape != (np.shape(Y)[0],) or not (np.any(label == 0) and np.any(label == 1)):
            raise ValueError("the oracle needs the ground-truth label (N,) with unperturbed (0) and perturbed (1) samples")
        return super().fit(X, Y, label)
