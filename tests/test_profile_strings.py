"""Issue 30: no profile string reaches the generated C or Makefile unescaped.

Two walls: the profile refuses unplain text (``profile_rules``: ``[meta] name`` printable, no
comment or line-continuation sequence; ``[controller] mcu`` an avr-gcc name), and the generator
escapes whatever reaches it (``firmware/escape.py``).  The second wall is tested with the first
bypassed (``model_construct``): hostile names and file names are generated into a tree that
must still compile, and whose Makefile must run no command of theirs.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import ProfileError
from vsatctl.firmware.escape import comment_text
from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import ToolchainError, avr_tools

try:
    avr_tools()
    NO_AVR = ""
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    NO_AVR = str(exc)
needs_avr = pytest.mark.skipif(bool(NO_AVR), reason=NO_AVR or "avr-gcc present")
needs_make = pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")

#: names that would run a command at make, end a C comment, or splice a line
HOSTILE = [
    "X\nall:\n\t@touch PWNED\n#",
    "X */ int pwned = 1; /*",
    "X /* nested",
    "X\\",
    "X ??/",
    "X\r\n.PHONY: x\nx:\n\t@touch PWNED",
    "$(shell touch PWNED)",
    "X\u2028*/",
    "\x00",
    "",
    " padded ",
    "x" * 65,
]


@pytest.mark.parametrize("name", HOSTILE, ids=range(len(HOSTILE)))
def test_the_profile_refuses_an_unplain_name(profile, name):
    with pytest.raises(ProfileError, match=r"meta\.name") as info:
        profile.replace(meta={"name": name})
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "mcu", ["atmega64\n", "ATmega64 */", "avr", "x86", "", "atmega64; touch F", "ATmega６４"]
)
def test_the_profile_refuses_an_mcu_avr_gcc_does_not_name(profile, mcu):
    with pytest.raises(ProfileError, match=r"controller\.mcu .*avr-gcc MCU name"):
        profile.replace(controller={"mcu": mcu})


def test_plain_names_and_other_mcus_load_but_the_firmware_is_for_the_atmega64(profile):
    from vsatctl.errors import ConfigError

    p = profile.replace(meta={"name": "Ku 1.2 m #2 (roof, east)"}, controller={"mcu": "atmega64"})
    assert p.name == "Ku 1.2 m #2 (roof, east)"
    with pytest.raises(ConfigError, match="ATmega64 only"):
        firmware_loop(profile.replace(controller={"mcu": "ATmega128"}))


def _safe(s: str) -> None:
    assert all(0x20 <= ord(c) < 0x7F for c in s), s
    for seq in ("*/", "/*", "??", "\\"):
        assert seq not in s, (seq, s)


@settings(max_examples=300)
@given(st.text())
def test_comment_text_is_one_safe_line_for_any_string(s):
    _safe(comment_text(s))
    assert len(comment_text(s)) <= 200


def _hostile_loop(fl, name: str):
    """``fl`` on a profile named ``name``, bypassing the profile's validation."""
    p = fl.profile
    meta = type(p.meta).model_construct(name=name, description="")
    return dataclasses.replace(fl, profile=p.model_copy(update={"meta": meta}))


@pytest.fixture(scope="module")
def fl(profile):
    return firmware_loop(profile)


def _make_n(out) -> str:
    r = subprocess.run(["make", "-n", "-C", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


def _assert_layout_unchanged(out, reference) -> None:
    """Every rendered file has the reference's line count: no text broke a line."""
    for f in ("Makefile", "vsat_config.h", "vsat_params.c", "vsat_tables.c"):
        a, b = (out / f).read_text(), (reference / f).read_text()
        assert a.count("\n") == b.count("\n"), f
        code = [ln for ln in a.splitlines() if "PWNED" in ln and not ln.startswith(("#", " *"))]
        assert not code, code


@pytest.fixture(scope="module")
def reference(fl, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    generate(fl, out)
    return out


@needs_make
@pytest.mark.parametrize("name", HOSTILE[:8], ids=range(8))
def test_make_runs_no_command_of_a_hostile_name(fl, reference, tmp_path, name):
    out = tmp_path / "fw"
    # the file name is the profile's source, written into vsat_config.h's comment
    generate(_hostile_loop(fl, name), out, profile_source=f"/tmp/{name}.toml")
    _assert_layout_unchanged(out, reference)
    assert _make_n(out) == _make_n(reference).replace(str(reference), str(out))
    assert "PWNED" not in _make_n(out)


@needs_avr
@needs_make
def test_a_tree_generated_from_hostile_strings_builds(fl, tmp_path):
    out = tmp_path / "fw"
    name = "X */ int pwned = 1; /* ??/ \\"
    generate(_hostile_loop(fl, name), out, profile_source="a\n*/ #error pwned /*\n.toml")
    r = subprocess.run(["make", "-C", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert not (out / "PWNED").exists() and (out / "vsat.hex").exists()
    assert (
        "pwned"
        not in subprocess.run(
            ["avr-nm", str(out / "vsat.elf")], capture_output=True, text=True
        ).stdout
    )


@needs_make
@settings(max_examples=40)
@given(st.text(max_size=40))
def test_any_name_is_refused_or_generates_a_safe_tree(fl, reference, tmp_path_factory, name):
    from pydantic import ValidationError

    from vsatctl.profile import Meta

    try:
        Meta(name=name)
    except ValidationError:
        refused = True
    else:
        refused = False
    out = tmp_path_factory.mktemp("any")
    generate(_hostile_loop(fl, name), out, profile_source=name)
    _assert_layout_unchanged(out, reference)
    text = (out / "Makefile").read_text()
    assert text.splitlines()[0].startswith("# Makefile of the ")
    if not refused and name.isascii():  # a plain name is written as it is
        assert comment_text(name) == name
    assert _make_n(out) == _make_n(reference).replace(str(reference), str(out))
