"""pytest plugin of ./test.sh: the tests that need a Debian package which could not be
installed (VSATCTL_MISSING_PACKAGES, space separated) skip with that reason."""

from __future__ import annotations

import os

import pytest

#: package -> the tests (node id prefixes) that need it
NEEDS = {
    "chromium": ("tests/test_report.py::test_report_opens_in_headless_chromium",),
    "libhamlib-utils": ("tests/test_rotctld_conformance.py", "tests/test_server_rotctl.py"),
    "gcc-avr": (
        "tests/test_firmware_build.py::test_build",
        "tests/test_firmware_build.py::test_generated_makefile",
        "tests/test_firmware_pil.py",
    ),
    "avr-libc": (
        "tests/test_firmware_build.py::test_build",
        "tests/test_firmware_build.py::test_generated_makefile",
        "tests/test_firmware_pil.py",
    ),
    "binutils-avr": (
        "tests/test_firmware_build.py::test_build",
        "tests/test_firmware_build.py::test_generated_makefile",
        "tests/test_firmware_pil.py",
    ),
    "gcc": ("tests/test_firmware_sil.py", "tests/test_firmware_pil.py"),
    "libc6-dev": ("tests/test_firmware_sil.py", "tests/test_firmware_pil.py"),
    "simavr": ("tests/test_firmware_pil.py",),
    "libsimavr-dev": ("tests/test_firmware_pil.py",),
    "libelf-dev": ("tests/test_firmware_pil.py",),
    "pkg-config": ("tests/test_firmware_pil.py",),
}


def pytest_collection_modifyitems(config, items):
    missing = os.environ.get("VSATCTL_MISSING_PACKAGES", "").split()
    for item in items:
        for pkg in missing:
            if any(item.nodeid.startswith(p) for p in NEEDS.get(pkg, ())):
                item.add_marker(
                    pytest.mark.skip(
                        reason=f"Debian package {pkg} is not installed (./test.sh could not "
                        f"install it: run it as root or with sudo, or apt-get install {pkg})"
                    )
                )
                break
