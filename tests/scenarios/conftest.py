import pytest


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory):
    """One `sea reproduce --quick` for the whole session: (out dir, summaries)."""
    from scenarios.common import Progress
    from scenarios.reproduce import reproduce

    out = tmp_path_factory.mktemp("reproduce")
    summaries = reproduce(out, quick=True, seed=0, progress=Progress("test", enabled=False))
    return out, summaries
