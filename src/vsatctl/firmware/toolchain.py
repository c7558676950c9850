"""The external tools of ``vsatctl firmware``: avr-gcc/avr-size, the host C compiler, simavr.

A missing tool is one line naming the Debian packages that provide it."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from ..errors import VsatctlError

AVR_PACKAGES = "gcc-avr avr-libc binutils-avr"
SIMAVR_PACKAGES = "simavr libsimavr-dev libelf-dev pkg-config"
AVR_LIBC_HEADER = Path("/usr/lib/avr/include/avr/io.h")


class ToolchainError(VsatctlError):
    """A compiler, library or emulator the firmware commands need is not installed."""


class BudgetError(VsatctlError):
    """The firmware exceeds a flash, RAM or CPU budget of the profile."""


def _need(tool: str, packages: str) -> str:
    path = shutil.which(tool)
    if path is None:
        raise ToolchainError(
            f"{tool} not found: install the Debian packages {packages} "
            f"(sudo apt-get install {packages})"
        )
    return path


def avr_tools() -> dict[str, str]:
    """avr-gcc, avr-objcopy, avr-size and avr-nm, with avr-libc's headers."""
    tools = {t: _need(t, AVR_PACKAGES) for t in ("avr-gcc", "avr-objcopy", "avr-size", "avr-nm")}
    probe = subprocess.run(
        [tools["avr-gcc"], "-mmcu=atmega64", "-E", "-x", "c", "-"],
        input="#include <avr/io.h>\n",
        capture_output=True,
        text=True,
    )
    if probe.returncode != 0:
        raise ToolchainError(
            f"avr-libc headers not found: install the Debian packages "
            f"{AVR_PACKAGES} (sudo apt-get install {AVR_PACKAGES})"
        )
    return tools


#: the host compiler's flags for a shared library of the firmware's C (SIL core, PIL harness):
#: C99, every warning an error
HOST_SHARED_CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC")


def host_cc() -> str:
    for cc in ("cc", "gcc", "clang"):
        if shutil.which(cc):
            return shutil.which(cc)
    raise ToolchainError("no host C compiler (cc) found: install the Debian package gcc")


def simavr_flags() -> list[str]:
    """Compiler and linker flags of libsimavr (pkg-config)."""
    pc = _need("pkg-config", SIMAVR_PACKAGES)
    r = subprocess.run([pc, "--cflags", "--libs", "simavr"], capture_output=True, text=True)
    if r.returncode != 0:
        raise ToolchainError(
            f"libsimavr not found by pkg-config: install the Debian packages "
            f"{SIMAVR_PACKAGES} (sudo apt-get install {SIMAVR_PACKAGES})"
        )
    return r.stdout.split() + ["-lelf"]


def run(cmd: list[str], what: str, cwd: Path | None = None) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        msg = (r.stderr or r.stdout).strip().splitlines()
        raise VsatctlError(f"{what} failed: {' | '.join(msg[:6])}")
    return r.stdout + r.stderr
