"""The environment's schedules against their documented shapes and bounds (issue 22,
tools/mutants.py on testbed/perturbation.py).  Each test names the defects it kills."""
import numpy as np
import pytest

from testbed.perturbation import HandEpisode, HandPerturbation, random_strikes


def test_each_hand_shape_at_closed_form_instants():
    """Kills slips in HandPerturbation.torque's shapes: a 1 s push of 0.6 N m from t = 2 s with
    0.15 s ramps is 0.6 s / 0.15 at 0.05 s into a trapezoid's rise and flat inside it, the raised
    cosine 0.5 - 0.5 cos(pi s / r) on a smooth one's rise and fall, a linear lean-in a s / d for
    ramp-release, flat for a step, and 0 before, after and at the end of the latter two."""
    t = 2.0 + np.array([-0.01, 0.0, 0.05, 0.5, 0.95, 0.999, 1.0, 1.01])
    for shape, expected in {
        "trapezoid": [0, 0, 0.2, 0.6, 0.2, 0.004, 0, 0],
        "smooth": [0, 0, 0.6 * (0.5 - 0.5 * np.cos(np.pi / 3)), 0.6, 0.6 * (0.5 - 0.5 * np.cos(np.pi / 3)),
                   0.6 * (0.5 - 0.5 * np.cos(np.pi * 0.001 / 0.15)), 0, 0],
        "ramp-release": [0, 0, 0.03, 0.3, 0.57, 0.5994, 0, 0],
        "step": [0, 0.6, 0.6, 0.6, 0.6, 0.6, 0, 0],
    }.items():
        hand = HandPerturbation((HandEpisode(2.0, 1.0, 0.6, shape),), ramp=0.15)
        np.testing.assert_allclose(hand.torque(t), expected, rtol=0, atol=1e-9, err_msg=shape)


@pytest.mark.parametrize("seed", range(5))
def test_random_strikes_fit_their_window_and_gaps(seed):
    """Kills random_strikes' free span `(n - 1) * min_gap` made `n` or `n - 2` gaps: the n strikes
    lie in [start, duration - 0.5] s, at least min_gap apart, and n strikes whose gaps fill the
    window exactly (span 0) are refused while a span of 0.3 s fits."""
    rng = np.random.default_rng(seed)
    times = np.array([s.t for s in random_strikes(4.6, rng, n=5, start=0.5, min_gap=0.6)])
    assert times.min() >= 0.5 and times.max() <= 4.6 - 0.5
    assert np.all(np.diff(times) >= 0.6 - 1e-12)
    with pytest.raises(ValueError, match="cannot fit 5 strikes"):
        random_strikes(3.4, rng, n=5, start=0.5, min_gap=0.6)  # 3.4 - 0.5 - 0.5 - 4 x 0.6 = 0
    assert len(random_strikes(3.7, rng, n=5, start=0.5, min_gap=0.6)) == 5  # span 0.3 s < one gap


def test_a_probe_sweep_visits_every_waypoint_at_its_speed():
    """Kills slips in ProbeDrive.sweep: the direction `sign(b - a) * s` made `/ s`, the last leg
    dropped (`waypoints[:-1]` made `[:-2]` or `[:0]`), and the speed check `> 0` made `> 1` (a
    sweep at 0.5 rad/s is refused) or `> -1` (speed 0 accepted).  Closed form: dwell at the
    start, each leg ends on its waypoint, the speed never exceeds `speed` and is `speed` on the
    cruise stretches, and the sweep ends on the last waypoint."""
    from testbed.perturbation import ProbeDrive
    dt, dwell = 1e-3, 0.3
    p = ProbeDrive.sweep((0.0, 0.5, -0.2), 0.5, dt, ramp=0.2, dwell=dwell)
    th = p.theta
    assert np.all(th[:300] == 0.0)
    v = np.diff(th) / dt
    assert np.max(np.abs(v)) <= 0.5 + 1e-9
    cruise = p.cruise[1:] & p.cruise[:-1]
    np.testing.assert_allclose(np.abs(v[cruise]), 0.5, rtol=1e-9)
    assert th.max() == pytest.approx(0.5, abs=1e-12) and th[-1] == pytest.approx(-0.2, abs=1e-12)
    assert np.all(th[-300:] == th[-1])  # the dwell on the last waypoint
    # leg 2 moves down: sign(b - a) = -1
    assert v[np.argmax(th):].min() == pytest.approx(-0.5, rel=1e-9)
    for bad in (0.0, -0.5):
        with pytest.raises(ValueError, match="probe speed must be positive"):
            ProbeDrive.sweep((0.0, 0.5), bad, dt)


def test_a_sweep_needs_two_waypoints_and_two_suffice():
    """Kills the waypoint check `< 2` made `< 3` or `< 1`."""
    from testbed.perturbation import ProbeDrive
    assert ProbeDrive.sweep((0.0, 0.4), 0.5, 1e-3).theta[-1] == pytest.approx(0.4, abs=1e-12)
    with pytest.raises(ValueError, match="at least two waypoints"):
        ProbeDrive.sweep((0.3,), 0.5, 1e-3)


def test_random_strike_speeds_span_the_documented_range():
    """Kills the default speed range (1.0, 3.0) m/s (docs/design.md section 2) changed at its
    lower end (to 0 or 2): 40 strikes' speeds lie in [1, 3] and reach below 1.5 m/s; both
    sides occur and each is +1 or -1."""
    strikes = random_strikes(40 * 0.7 + 1.0, np.random.default_rng(7), n=40, min_gap=0.6)
    speeds = np.array([s.speed for s in strikes])
    assert speeds.min() >= 1.0 and speeds.max() <= 3.0 and speeds.min() < 1.5
    assert {s.side for s in strikes} == {-1.0, 1.0}
