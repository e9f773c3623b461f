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
