"""IdentifyConfig's refusal of a run too short for the classifier counts samples at the run's own
dataset rate (``rate_hz``), not at the default 20 Hz."""
import pytest

from learning import MIN_SAMPLES
from scenarios.cli.common import UsageError
from scenarios.identify import IdentifyConfig


@pytest.mark.parametrize("rate_hz", [20.0, 50.0, 100.0])
def test_too_short_a_run_is_refused_at_its_own_rate(rate_hz):
    shortest = MIN_SAMPLES / rate_hz  # s
    IdentifyConfig(duration=shortest, rate_hz=rate_hz)  # exactly enough samples: accepted
    with pytest.raises(UsageError, match=f"fewer than {MIN_SAMPLES} samples at {rate_hz:g} Hz"):
        IdentifyConfig(duration=0.9 * shortest, rate_hz=rate_hz)


def test_a_faster_rate_accepts_what_20_hz_refuses():
    with pytest.raises(UsageError):
        IdentifyConfig(duration=0.5 * MIN_SAMPLES / 20.0)
    IdentifyConfig(duration=0.5 * MIN_SAMPLES / 20.0, rate_hz=50.0)
