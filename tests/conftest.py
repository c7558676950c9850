import pytest

from vsatctl import ElevationLinkage, load_profile


@pytest.fixture(scope="session")
def profile():
    return load_profile()


#: the thesis's tuned loop (SPEC 10, thesis 4.3) as [loop] keys: PI 2.4/5 with the 350/350
#: trapezoid, none of the built-in loop's beyond-PI blocks
THESIS_LOOP = {
    "controller": "pi", "kp": 2.4, "ki": 5.0, "feedforward": 0.0, "anti_windup": None,
    "trajectory": "trapezoid", "vmax_bits_s": 350.0, "accel_bits_s2": 350.0,
    "jerk_bits_s3": None, "vmax_down_bits_s": None, "governor_bits": None,
    "governor_decel_bits_s2": None, "shaper": None, "shaper_zeta": None, "shaper_freq_hz": None,
}  # fmt: skip


@pytest.fixture(scope="session")
def thesis_profile():
    """The built-in profile with the thesis's loop as its [loop] (tests written on it)."""
    return load_profile().replace(loop=THESIS_LOOP)


@pytest.fixture(scope="session")
def linkage(profile):
    return ElevationLinkage(profile)
