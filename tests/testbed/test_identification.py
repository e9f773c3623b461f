"""The identification protocol: coverage, labels, filtering, determinism."""
import numpy as np
import pytest

from scenarios.identify import DEFAULT_DURATION, IdentifyConfig, run_identify


@pytest.fixture(scope="module")
def ident():
    return run_identify(IdentifyConfig(seed=0))


def test_covers_range_of_motion_both_directions(ident):
    traj = ident.traj
    assert traj.theta.min() < -1.2 and traj.theta.max() > 1.2
    # both directions, each over most of the range
    for sign in (1, -1):
        moving = sign * traj.theta_dot > 0.1
        assert moving.mean() > 0.3
        assert np.ptp(traj.theta[moving]) > 2.2
    assert traj.meta["warnings"] == {}


def test_every_region_is_crossed_three_times_each_way(ident):
    """Three passes (docs/learning.md "The default protocol: three passes"): with two, a pushed pass and a clean one
    can trade places in the SEM's split (tests/learning/test_pass_swap.py); a third clean crossing decides."""
    theta = ident.traj.theta
    for level in np.linspace(-1.1, 1.1, 9):
        above = theta > level
        up, down = np.sum(~above[:-1] & above[1:]), np.sum(above[:-1] & ~above[1:])
        assert up >= 3 and down >= 3, (level, up, down)


def test_paper_sized_dataset_with_labels(ident):
    s, hand = ident.samples, ident.hand
    assert len(s.t) == 495  # three passes of the paper's 8.25 s period at 20 Hz (the paper: two, 330 samples)
    assert np.allclose(np.diff(s.t), 0.05)
    share = np.mean(s.label == 1)
    assert 0.2 < share < 0.4  # docs/design.md section 3: pushed about 25-35 % of the time
    assert 0.25 <= hand.share_of(DEFAULT_DURATION) <= 0.35
    assert np.all(np.isin(s.label, (-1, 0, 1)))


def test_filtered_derivatives_match_truth(ident):
    """theta_dot / theta_ddot come from the encoder only; compare with the simulator's truth."""
    traj, s = ident.traj, ident.samples
    idx = np.searchsorted(traj.t, s.t)
    err = s.theta_dot - traj.theta_dot[idx]
    assert np.sqrt(np.mean(err[5:-5] ** 2)) < 0.02  # rad/s against ~1 rad/s sweeps
    acc_true = np.gradient(traj.theta_dot, traj.t)
    # compare with the same smoothing scale: a 0.1 s moving average of the true acceleration
    k = np.ones(101) / 101
    acc_smooth = np.convolve(acc_true, k, mode="same")
    err = s.theta_ddot - acc_smooth[idx]
    assert np.median(np.abs(err[5:-5])) < 0.2


def test_labels_follow_the_force_sensor(ident):
    """Labels against the 1 kHz force sensor, recomputed here from the trajectory."""
    traj, s, hand = ident.traj, ident.samples, ident.hand
    per = 50
    n = len(s.t)
    ext_abs = np.abs(traj.tau_ext[: n * per]).reshape(n, per).mean(axis=1)
    hand_abs = np.abs(traj.tau_hand[: n * per]).reshape(n, per).mean(axis=1)
    # the force sensor agrees with what the hand applied (the 1 g pad aside)
    assert np.max(np.abs(ext_abs - hand_abs)) < 2e-3
    assert np.array_equal(s.label == 1, ext_abs > 0.05)
    assert np.array_equal(s.label == 0, ext_abs < 0.02)
    # every hand episode shows up as perturbed samples
    for e in hand.episodes:
        inside = (s.t > e.onset + 0.2) & (s.t < e.onset + e.duration - 0.2)
        assert np.all(s.label[inside] == 1)
    assert np.allclose(s.tau_ext, traj.tau_ext[: n * per].reshape(n, per).mean(axis=1))


def test_same_seed_same_dataset_bit_for_bit(ident):
    s0 = ident.samples
    s1 = run_identify(IdentifyConfig(seed=0)).samples
    for k, v in s0.arrays().items():
        assert np.array_equal(v, s1.arrays()[k]), k
    s2 = run_identify(IdentifyConfig(seed=1)).samples
    assert not np.array_equal(s0.tau, s2.tau)
