import pytest

from vsatctl import ElevationLinkage, load_profile
from vsatctl.profile import THESIS_LOOP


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
