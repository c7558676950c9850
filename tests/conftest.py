"""Shared fixtures, and the Hypothesis profiles (issue 28).

Hypothesis runs derandomised by default -- in CI, in ./test.sh and in a plain ``pytest``:
profile ``"ci"`` (derandomize=True, so no example database, and print_blob=True).  Each
property test draws the same examples on every run, so a failure reproduces anywhere and a
green run stays green.  A failure a run finds is kept as an explicit ``@example(...)`` on its
test (as test_firmware_sil.test_trapezoid_matches_python keeps issue 28's), so the ci
profile replays it for ever; the printed ``@reproduce_failure`` blob replays the exact
shrunk case meanwhile.

The randomised run (fresh examples each run, to look for new failures; slower to trust):

    ./test.sh --hypothesis-profile=randomised          # or
    VSATCTL_HYPOTHESIS=randomised ./test.sh -k firmware

It keeps the failures it finds in the local, untracked example database .hypothesis/ and
replays them first on the next randomised run; turn each into an ``@example``.
"""

import os

import pytest
from hypothesis import HealthCheck, settings

from vsatctl import ElevationLinkage, load_profile
from vsatctl.profile import THESIS_LOOP

#: the environment variable naming the Hypothesis profile ("ci" unless set)
HYPOTHESIS_PROFILE_ENV = "VSATCTL_HYPOTHESIS"

settings.register_profile(
    "ci",
    derandomize=True,  # implies database=None
    print_blob=True,
    deadline=None,  # timing on a shared machine must not decide a test
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "randomised",
    derandomize=False,  # the default database, .hypothesis/examples (untracked)
    print_blob=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
# --hypothesis-profile (the Hypothesis pytest plugin) overrides this once pytest is configured
settings.load_profile(os.environ.get(HYPOTHESIS_PROFILE_ENV) or "ci")


@pytest.fixture(scope="session")
def profile():
    return load_profile()


@pytest.fixture(scope="session")
def thesis_profile():
    """The built-in profile with the thesis's loop as its [loop] (tests written on it)."""
    return load_profile().replace(loop=THESIS_LOOP)


@pytest.fixture(scope="session")
def linkage(profile):
    return ElevationLinkage(profile)
