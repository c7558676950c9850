"""The serial parser of the firmware (vsat_proto.c) on the host under AddressSanitizer and
UndefinedBehaviorSanitizer, against a Python oracle of the protocol, on hypothesis input."""

from __future__ import annotations

import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import ToolchainError, host_cc
from vsatctl.firmware.wire import LINE_MAX

try:
    CC = host_cc()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

DRIVER = r"""
#include <stdio.h>
#include "vsat_proto.h"
int main(void)
{
    static vsat_line_t line;
    vsat_request_t r;
    int c;
    while ((c = getchar()) != EOF) {
        uint8_t ev = vsat_line_feed(&line, (uint8_t)c);
        if (ev == VSAT_LINE_DROPPED) {
            printf("D\n");
        } else if (ev == VSAT_LINE_READY) {
            vsat_parse_line(line.buf, &r);
            if (r.what & VSAT_REQ_BAD) {
                printf("B\n");
            } else {
                printf("%u %ld %ld %c %ld %c\n", (unsigned)r.what, (long)r.az_mdeg,
                       (long)r.el_mdeg, r.ext ? r.ext : '-', (long)r.ext_value,
                       r.action ? r.action : '-');
            }
        }
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def parser(profile, tmp_path_factory):
    d = tmp_path_factory.mktemp("proto")
    generate(firmware_loop(profile), d)
    (d / "driver.c").write_text(DRIVER)
    exe = d / "proto"
    flags = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
    r = subprocess.run(
        [CC, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", *flags, "-I", str(d),
         "-o", str(exe), str(d / "driver.c"), str(d / "vsat_proto.c")],
        capture_output=True, text=True,
    )  # fmt: skip
    if r.returncode != 0:  # pragma: no cover - a compiler without the sanitizers
        r = subprocess.run(
            [CC, "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-I", str(d), "-o", str(exe),
             str(d / "driver.c"), str(d / "vsat_proto.c")],
            capture_output=True, text=True, check=True,
        )  # fmt: skip

    def run(data: bytes) -> list[str]:
        out = subprocess.run([str(exe)], input=data, capture_output=True, timeout=30)
        assert out.returncode == 0, out.stderr.decode()[-2000:]
        return out.stdout.decode().splitlines()

    return run


# --- the oracle: the protocol as vsat_proto.h states it ------------------------------------
def _mdeg(s: str):
    neg = s[:1] == "-"
    if s[:1] in "+-" and s:
        s = s[1:]
    if s.count(".") > 1 or not s or any(ch not in "0123456789." for ch in s):
        return None
    ip, _, fp = s.partition(".")
    if len(ip) > 6 or (not ip and not fp):
        return None
    v = int(ip or "0") * 1000 + int((fp[:3] + "000")[:3]) + (len(fp) > 3 and fp[3] >= "5")
    return -v if neg else v


def _int(s: str):
    neg = s[:1] == "-"
    if s[:1] in "+-" and s:
        s = s[1:]
    if not s or not s.isdigit() or not s.isascii():
        return None
    v = 0
    for ch in s:
        v = v * 10 + int(ch)
        if v > 99999:
            return None
    return -v if neg else v


def oracle_line(text: str) -> str:
    what, az, el, ext, val, act = 0, 0, 0, "-", 0, "-"
    actions = {"MU": "U", "MD": "D", "ML": "L", "MR": "R", "PARK": "K", "RESET": "Z"}
    for tok in text.replace("\t", " ").split(" "):
        if not tok:
            continue
        if tok in actions:
            if what & 0x100:
                return "B"
            what |= 0x100
            act = actions[tok]
        elif tok.startswith("AZ") or tok.startswith("EL"):
            bit_get, bit_set = (4, 1) if tok[0] == "A" else (8, 2)
            if len(tok) == 2:
                what |= bit_get
                continue
            what |= bit_set
            v = _mdeg(tok[2:])
            if v is None:
                return "B"
            az, el = (v, el) if tok[0] == "A" else (az, v)
        elif tok in ("SA", "SE"):
            what |= 16 if tok == "SA" else 32
        elif tok in ("GS", "GE", "XF"):  # the status, error and fault queries
            what |= {"GS": 0x200, "GE": 0x400, "XF": 0x800}[tok]
        elif tok[:1] == "X" and len(tok) > 2 and tok[1] in "TPKGSR":
            if what & 64:
                return "B"
            what |= 64
            ext, v = tok[1], _int(tok[2:])
            if v is None or (ext == "T" and v not in (0, 1)) or (ext == "R" and v != 1):
                return "B"
            val = v
        else:
            return "B"
    return f"{what} {az} {el} {ext} {val} {act}"


def oracle(data: bytes) -> list[str]:
    out, buf, bad = [], bytearray(), False
    for c in data:
        if c in (10, 13):
            if bad:
                out.append("D")
            elif buf:
                out.append(oracle_line(buf.decode()))
            buf, bad = bytearray(), False
        elif c < 0x20 or c > 0x7E or len(buf) >= LINE_MAX:
            bad = True
        elif not bad:
            buf.append(c)
    return out


TOKENS = ["AZ", "EL", "SA", "SE", "AZ180.0", "EL40.0", "EL-3.25", "EL.5", "EL1.23456", "XT1",
          "XT0", "XT2", "XP-150", "XK50", "XG4000", "XG1e3", "EL999999", "EL1234567", "AZ+1",
          "EL-", "EL.", "X", "XP", "#", "\t", " ", "  ", "MU", "MD", "ML", "MR", "MX", "PARK",
          "PARKING", "RESET", "RESE", "M", "GS", "GE", "GX", "XF", "XF1", "XS2626", "XS0",
          "XS-1", "XR1", "XR0", "XR", "G"]  # fmt: skip
lines = st.lists(st.sampled_from(TOKENS), max_size=8).map(lambda t: " ".join(t).encode() + b"\n")
noise = st.binary(max_size=80)
streams = st.lists(st.one_of(lines, lines, noise), max_size=30).map(b"".join)


@settings(max_examples=60, deadline=None)
@given(streams)
def test_parser_equals_the_oracle_under_sanitizers(parser, data):
    assert parser(data) == oracle(data)


def test_hamlib_lines(parser):
    """The lines rotctl -m 202 writes (P, p, S, K, R, M seen on a pty), an oversized and a
    binary line."""
    got = parser(b"AZ180.0 EL40.0\nAZ EL \nSA SE \n" + b"E" * 500 + b"\n\xff\xfe\n")
    assert got == ["3 180000 40000 - 0 -", "12 0 0 - 0 -", "48 0 0 - 0 -", "D", "D"]
    got = parser(b"EL1.23456\nXP-150\nEL40.0 EL#\nPARK\nRESET\nML\nMU MD\n")
    assert got == ["2 0 1235 - 0 -", "64 0 0 P -150 -", "B", "256 0 0 - 0 K", "256 0 0 - 0 Z",
                   "256 0 0 - 0 L", "B"]  # fmt: skip
