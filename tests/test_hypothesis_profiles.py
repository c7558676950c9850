"""The Hypothesis profiles of tests/conftest.py: derandomised unless a randomised run is
asked for (issue 28)."""

from __future__ import annotations

import os

from hypothesis import given, settings
from hypothesis import strategies as st


def expected_profile(pytestconfig) -> str:
    return (
        pytestconfig.getoption("--hypothesis-profile")
        or os.environ.get("VSATCTL_HYPOTHESIS")
        or "ci"
    )


def test_the_default_run_is_derandomised(pytestconfig):
    name = expected_profile(pytestconfig)
    assert settings.get_current_profile_name() == name
    current = settings()
    assert current.print_blob and current.deadline is None
    if name == "ci":
        assert current.derandomize and current.database is None
    elif name == "randomised":
        assert not current.derandomize and current.database is not None


@settings(max_examples=5)
@given(st.integers())
def test_a_tests_own_settings_inherit_the_profile(n):
    """``@settings(max_examples=...)`` on a test keeps the profile's derandomize."""
    assert settings().max_examples == 5  # the test's own settings object
    assert settings().derandomize == (settings.get_current_profile_name() == "ci")
