"""Online mode estimation (controllers.modes): the forward filter against enumeration,
switching latency against its closed-form bound, no false switch on a constant mode,
the rig with no payload, and the switching feedforward."""
import itertools
import math

import numpy as np
import pytest

from controllers import (
    AnalyticGravity,
    ControllerError,
    FeatureMismatchError,
    GainError,
    ImpedanceController,
    ModeEstimator,
    SwitchingFeedforward,
    UnknownFeedforwardError,
    filter_update,
)

G, R = 9.81, 0.10
#: m g r (N m) of the 0.73 kg link with 0 / 0.3 / 0.6 kg at 0.10 m.
MGR = tuple((0.73 + m) * G * R for m in (0.0, 0.3, 0.6))


class Const:
    """A model m(theta, theta_dot) = c (N m)."""

    def __init__(self, c):
        self.c = c

    def __call__(self, theta, theta_dot):
        return self.c


class Physics:
    """Quasi-static load model of mode k from docs/design.md section 2: gravity M sin theta,
    Coulomb 0.05 + 0.15 |M sin theta| with a 0.02 rad/s sgn deadband, viscous 0.01 (N m)."""

    has_residual = True

    def __init__(self, M):
        self.M, self.name = M, f"physics-{M:.3f}"

    def position_part(self, theta):
        return self.M * math.sin(theta)

    def potential(self, theta):
        return -self.M * (1.0 - np.cos(np.asarray(theta, dtype=float)))

    def __call__(self, theta, theta_dot):
        s = math.sin(theta)
        sg = 1.0 if theta_dot > 0.02 else (-1.0 if theta_dot < -0.02 else 0.0)
        return self.M * s + (0.05 + 0.15 * abs(self.M * s)) * sg + 0.01 * theta_dot


# ------------------------------------------------------------ (a) enumeration
def brute_force_marginals(ll, pi):
    """p(w_t | y_0..t) by summing p(w_0..t, y_0..t) over all K^(t+1) label sequences
    (sticky prior of paper Sec. IV-B, eq. (16), p(w_0) = 1/K)."""
    T, K = ll.shape
    out = np.zeros((T, K))
    for t in range(T):
        for seq in itertools.product(range(K), repeat=t + 1):
            logp = -math.log(K) + sum(ll[s, w] for s, w in enumerate(seq))
            logp += sum(math.log(pi if a == b else (1 - pi) / (K - 1)) for a, b in itertools.pairwise(seq))
            out[t, seq[-1]] += math.exp(logp)
        out[t] /= out[t].sum()
    return out


def test_forward_filter_equals_enumeration_K3_T6():
    rng = np.random.default_rng(8)
    c, sigma, pi = (0.0, 0.3, 0.6), (0.1, 0.2, 0.15), 0.8
    y = rng.choice(c, 6) + rng.normal(0.0, 0.15, 6)
    est = ModeEstimator([Const(v) for v in c], sigma=sigma, pi=pi, decimation=1, sigma_floor=0.0, min_speed=0.0)
    for v in y:
        est.observe(0.0, 0.0, v, 0.0)
    ll = np.array([[-0.5 * ((yt - ck) / sk) ** 2 - math.log(sk) for ck, sk in zip(c, sigma)] for yt in y])
    expected = brute_force_marginals(ll, pi)
    assert np.max(np.abs(est.history().posterior - expected)) < 1e-12
    assert est.posterior == tuple(est.history().posterior[-1])
    # the bare update, from p(w_-1) uniform, and the MAP
    post = [1 / 3] * 3
    for t in range(6):
        post = filter_update(post, ll[t], pi)
        assert np.max(np.abs(np.array(post) - expected[t])) < 1e-12
    assert est.mode == int(np.argmax(expected[-1]))


def test_window_mean_and_inertia_term():
    """decimation 4: one update per 4 steps from the window means; with inertia the residual
    loses J_k (mean velocity change)/(4 dt) (closed form)."""
    est = ModeEstimator([Const(0.0), Const(1.0)], sigma=0.1, inertia=(0.01, 0.02), decimation=4,
                        sigma_floor=0.0, min_speed=0.0, dt=1e-3)
    ys = [0.1, 0.2, 0.3, 0.4, 1.0, 1.0, 1.0, 1.0]
    oms = [1.0] * 4 + [2.0] * 4
    for y, om in zip(ys, oms):
        est.observe(0.5, om, y, 0.05)
    h = est.history()
    assert est.n_updates == 2 and np.allclose(h.t, [0.003, 0.007])
    assert h.residual[0] == pytest.approx([0.30, -0.70])              # no previous window: no acceleration
    acc = (2.0 - 1.0) / 4e-3
    assert h.residual[1] == pytest.approx([1.05 - 0.01 * acc, 0.05 - 0.02 * acc])


# --------------------------------------------------------- (b) synthetic switching
#: |sin theta| = 0.5: adjacent payload modes differ by d = 0.147 N m
SIN = 0.5
THETA = math.asin(SIN)
NOISE = 0.03   # N m per control step, so 0.0095 N m on a 10-step window mean


def latency_bound(sigma, pi, K=3, decimation=10):
    """Updates until the new mode's log odds against any other, which start no lower than
    log(q / pi) (the prediction floor q = (1-pi)/(K-1)), pass 0: the evidence per update is
    (d^2 + 2 e d)/(2 sigma^2) for a gap d and window noise e; with |e| < 4 sd it is at least
    (d^2 - 8 sd d)/(2 sigma^2).  Plus one update for the window in which the switch falls."""
    d = (MGR[1] - MGR[0]) * SIN
    sd = NOISE / math.sqrt(decimation)
    per_update = (d * d - 8 * sd * d) / (2 * sigma * sigma)
    q = (1 - pi) / (K - 1)
    return math.ceil(math.log(pi / q) / per_update) + 1


def test_posterior_follows_switches_within_the_closed_form_latency():
    rng = np.random.default_rng(3)
    est = ModeEstimator([Physics(M) for M in MGR], sigma=0.08)    # defaults: pi, decimation 10
    dwell, n_switch = 2000, 30                                    # steps (2 s at 1 kHz)
    truth = [0]
    for _ in range(n_switch):
        truth.append(int((truth[-1] + rng.integers(1, 3)) % 3))
    latencies = []
    for seg, k in enumerate(truth):
        tau = Physics(MGR[k])(THETA, 0.5)
        for i in range(dwell):
            est.observe(THETA, 0.5, tau + NOISE * rng.standard_normal(), 0.0)
        h = est.history()
        seg_modes = h.mode[seg * dwell // 10:]
        assert np.all(seg_modes[-100:] == k)                         # held for the last second
        if seg:
            latencies.append(int(np.argmax(seg_modes == k)) + 1)      # updates until MAP = true
    bound = latency_bound(0.08, est.pi)
    assert bound <= 12, bound                                         # 120 ms at 100 Hz
    assert max(latencies) <= bound, (latencies, bound)


def test_constant_mode_with_noise_has_no_false_switch_over_60_s():
    """The load swings through theta = 0 (where the modes coincide) and stops at the ends
    (gated): true mode 1 of 3, once found, is never left in 60 s of noisy data."""
    rng = np.random.default_rng(11)
    est = ModeEstimator([Physics(M) for M in MGR], sigma=0.08)
    true = Physics(MGR[1])
    t = np.arange(60000) * 1e-3
    theta = 1.2 * np.sin(2 * np.pi * t / 10.0)
    theta_dot = 1.2 * 2 * np.pi / 10.0 * np.cos(2 * np.pi * t / 10.0)
    noise = NOISE * rng.standard_normal(len(t))
    for th, om, e in zip(theta.tolist(), theta_dot.tolist(), noise.tolist()):
        est.observe(th, om, true(th, om) + e, 0.0)
    h = est.history()
    found = int(np.argmax(h.mode == 1))
    assert h.t[found] < 1.0
    assert np.all(h.mode[found:] == 1) and h.switch_times()[-1] == h.t[found]
    assert 0 < est.n_gated < 0.1 * est.n_updates                      # the stops carried no evidence


# ----------------------------------------------------------------- (c) the rig
def rig_run(models, cycles=1):
    """Zero impedance (K_imp = B_imp = 0) with the probe sweeping +-1.2 rad at 0.5 rad/s, the
    switching feedforward over ``models`` in the loop; no payload on the rig."""
    from scenarios.protocols.zero_impedance import simulate_zero_impedance
    from testbed import Rig

    rig = Rig()
    est = ModeEstimator(models, sigma=0.08)
    ff = SwitchingFeedforward(est, models)
    traj, mask, _ = simulate_zero_impedance(rig, ff, cycles=cycles, seed=5)
    return traj, mask, est, ff


def test_port_sign_convention_on_the_rig():
    """tau + tau_ext = m g r sin theta + friction (load-side balance, quasi-static): on the
    probe's cruise, moving up, the remainder is the rig's Coulomb law 0.05 + 0.15 |mgr sin|
    (0.107 N m mean over the sweep), and moving down its negative."""
    traj, mask, _, _ = rig_run([Physics(M) for M in MGR])
    y = traj.tau_meas + traj.tau_ext - MGR[0] * np.sin(traj.theta)
    f_c = 0.05 + 0.15 * MGR[0] * np.abs(np.sin(traj.theta))
    for sign in (1, -1):
        m = mask & (np.sign(traj.theta_dot) == sign)
        assert np.mean(y[m]) == pytest.approx(sign * np.mean(f_c[m]), rel=0.1)


@pytest.mark.parametrize("order, true", [((0, 1, 2), 0), ((2, 1, 0), 2)])
def test_estimator_settles_on_the_true_mode_on_the_rig(order, true):
    traj, _, est, _ = rig_run([Physics(MGR[k]) for k in order])
    h = est.history()
    settled = h.t > 2.0
    moving = np.flatnonzero(~h.gated)
    assert est.mode == true and h.posterior[moving[-1], true] > 0.99   # the run ends at rest (gated)
    assert np.mean(h.mode[settled] == true) > 0.99
    assert np.all(h.mode[settled] == true)
    assert est.n_observed >= len(traj) - est.decimation            # fed once per control step


# -------------------------------------------------------- (d) switching feedforward
def primed(rule="map", post_mode=1):
    ffs = [AnalyticGravity(M, mass_error=0.0) for M in MGR]
    est = ModeEstimator(ffs, sigma=0.08, decimation=1, min_speed=0.0)
    sw = SwitchingFeedforward(est, ffs, rule=rule)
    sw(0.8, 0.5)
    for _ in range(20):
        sw.observe_port(MGR[post_mode] * math.sin(0.8), 0.0, 0.0)
        sw(0.8, 0.5)
    return sw, ffs, est


def test_map_rule_returns_exactly_the_chosen_models_torque():
    sw, ffs, est = primed("map", 2)
    assert est.mode == 2
    for th, om in ((0.8, 0.5), (-1.1, -0.3), (0.0, 0.0)):
        assert sw(th, om) == ffs[2](th, om)
        assert sw.position_part(th) == ffs[2].position_part(th)
    assert np.array_equal(sw.potential(np.array([0.3, 1.0])), ffs[2].potential(np.array([0.3, 1.0])))
    assert sw.split(0.8, 0.5) == (ffs[2].position_part(0.8), 0.0)    # gravity only: no residual


def test_blend_rule_returns_the_posterior_weighted_sum():
    sw, ffs, est = primed("blend", 1)
    est.posterior = (0.2, 0.5, 0.3)         # a planted posterior
    for th in (0.8, -1.1):
        expected = sum(w * f(th, 0.1) for w, f in zip(est.posterior, ffs))
        assert sw(th, 0.1) == pytest.approx(expected, abs=1e-15)
    th = np.array([0.4, 1.2])
    assert np.allclose(sw.potential(th), sum(w * f.potential(th) for w, f in zip(est.posterior, ffs)), atol=1e-15)


def test_storage_jump_at_a_switch_is_the_potential_difference():
    """Switching from mode 0 to mode 2 at theta: U_2 - U_0 = -(M_2 - M_0)(1 - cos theta) J."""
    sw, ffs, _est = primed("map", 0)
    for _ in range(30):
        sw.observe_port(MGR[2] * math.sin(0.8), 0.0, 0.0)
        sw(0.8, 0.5)
    jumps = sw.storage_jumps()
    assert list(jumps.new)[-1] == 2 and jumps.theta[-1] == 0.8
    assert jumps.jump[-1] + jumps.jump[:-1].sum() == pytest.approx(-(MGR[2] - MGR[0]) * (1 - math.cos(0.8)), abs=1e-12)
    assert sw.storage_jump(0.8, 0, 2) == pytest.approx(-(MGR[2] - MGR[0]) * (1 - math.cos(0.8)), abs=1e-15)
    assert sw.potential_of(1) == ffs[1].potential
    with pytest.raises(ValueError):
        jumps.jump[0] = 0.0


def test_switching_feedforward_in_the_impedance_controller():
    """ImpedanceController forwards observe_port; the first port reading (no call yet) is skipped."""
    sw, ffs, est = primed("map", 1)
    sw.reset()
    ctrl = ImpedanceController(0.0, 0.0, 0.0, sw)
    ctrl.observe_port(1.0, 0.0, 0.0)
    assert est.n_observed == 0 and est.n_updates == 0
    assert ctrl(0.0, 0.8, 0.5) == ffs[0](0.8, 0.5)                    # uniform posterior: MAP 0
    ctrl.observe_port(MGR[1] * math.sin(0.8), 0.0, 0.0)
    assert est.n_updates == 1


def test_history_is_immutable_and_nan_windows_are_skipped():
    est = ModeEstimator([Const(0.0), Const(1.0)], sigma=0.1, decimation=2, min_speed=0.0)
    for y in (1.0, 1.0, math.nan, 1.0, 1.0, 1.0):
        est.observe(0.0, 1.0, y, 0.0)
    h = est.history()
    assert est.n_rejected == 1 and list(h.gated) == [False, True, False]
    assert h.posterior[1].tolist() == h.posterior[0].tolist()          # kept, not poisoned
    for a in (h.t, h.posterior, h.mode, h.residual, h.gated):
        assert not a.flags.writeable
    with pytest.raises(AttributeError):
        h.t = None
    est.reset()
    assert est.posterior == (0.5, 0.5) and len(est.history().t) == 0
    table = AnalyticGravity(0.7)
    est = ModeEstimator([table, table], sigma=0.1, decimation=1)
    est.observe(math.nan, 1.0, 0.0, 0.0)                               # NaN encoder: refused, no raise
    assert est.n_rejected == 1 and est.posterior == (0.5, 0.5)


@pytest.mark.parametrize("kwargs, error, fix", [
    ({"models": [Const(0.0)]}, FeatureMismatchError, "K >= 2"),
    ({"sigma": 0.0}, GainError, "standard deviation"),
    ({"sigma": -0.1}, GainError, "standard deviation"),
    ({"sigma": (0.1, 0.1)}, FeatureMismatchError, "one per model"),
    ({"inertia": (0.01, 0.01)}, FeatureMismatchError, "one per model"),
    ({"pi": 1.0 / 3.0}, GainError, "(1/K, 1)"),
    ({"pi": 1.0}, GainError, "(1/K, 1)"),
    ({"pi": math.nan}, GainError, "finite"),
    ({"decimation": 0}, GainError, "whole number"),
    ({"models": [Const(0.0), 1.0, Const(1.0)]}, FeatureMismatchError, "callable"),
])
def test_estimator_errors_are_one_line_and_name_the_fix(kwargs, error, fix):
    args = {"models": [Const(0.0), Const(0.5), Const(1.0)], "sigma": 0.1}
    args.update(kwargs)
    with pytest.raises(error) as info:
        ModeEstimator(args.pop("models"), **args)
    assert isinstance(info.value, ControllerError)
    assert "\n" not in str(info.value) and fix in str(info.value)


def test_switching_feedforward_errors():
    ffs = [AnalyticGravity(M) for M in MGR]
    est = ModeEstimator(ffs, sigma=0.1)
    for bad, error, fix in ((lambda: SwitchingFeedforward(est, ffs[:2]), FeatureMismatchError, "one feedforward per mode"),
                            (lambda: SwitchingFeedforward(est, ffs, rule="vote"), UnknownFeedforwardError, "map, blend"),
                            (lambda: SwitchingFeedforward(ffs, ffs), FeatureMismatchError, "ModeEstimator"),
                            (lambda: SwitchingFeedforward(est, ffs).potential_of(3), FeatureMismatchError, "0..2")):
        with pytest.raises(error) as info:
            bad()
        assert "\n" not in str(info.value) and fix in str(info.value)


def test_a_switch_that_would_raise_the_storage_waits_for_an_angle_where_it_does_not():
    from controllers import AnalyticGravity

    # two position-only models whose potentials differ by (mgr_1 - mgr_0)(1 - cos theta)
    ffs = [AnalyticGravity(1.3, mass_error=0.0), AnalyticGravity(0.7, mass_error=0.0)]
    est = ModeEstimator(ffs, sigma=[0.05, 0.05])
    sw = SwitchingFeedforward(est, ffs, max_storage_step=0.005)
    sw._k = 0  # in use: the heavier model; the estimator says the lighter one (mode 1)
    est.mode = 1
    jump = sw.storage_jump(1.0, 0, 1)
    assert jump == pytest.approx((1.3 - 0.7) * (1 - math.cos(1.0)), rel=1e-9)  # U = -mgr (1 - cos theta)
    assert sw(1.0, 0.5) == pytest.approx(ffs[0](1.0, 0.5)) and sw.n_deferred == 1  # waits at 1 rad
    assert sw(0.05, 0.5) == pytest.approx(ffs[1](0.05, 0.5))  # switches near hanging: 0.6 (1 - cos 0.05) < 0.005
    assert list(sw.modes_in_use()) == [0, 1]
    with pytest.raises(GainError, match="max_storage_step"):
        SwitchingFeedforward(est, ffs, rule="blend", max_storage_step=0.01)
