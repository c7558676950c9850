"""firmware generate / build: the C tree from the profile, avr-gcc without warnings, budgets."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from vsatctl.cli.main import main
from vsatctl.control import ControllerSpec
from vsatctl.control.coefficients import KIND_LAYOUT
from vsatctl.firmware.build import build
from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import BudgetError, ToolchainError, avr_tools
from vsatctl.loop import resolve_loop

try:
    avr_tools()
    HAVE_AVR = ""
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    HAVE_AVR = str(exc)
needs_avr = pytest.mark.skipif(bool(HAVE_AVR), reason=HAVE_AVR)


def cli(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_generate_tree_and_constants(profile, tmp_path):
    fl = firmware_loop(profile)
    tree = generate(fl, tmp_path)
    assert set(tree.files) == {
        "Makefile",
        "main.c",
        "vsat_board.c",
        "vsat_board.h",
        "vsat_faults.c",
        "vsat_faults.h",
        "vsat_rest.c",
        "vsat_rest.h",
        "vsat_config.h",
        "vsat_control.c",
        "vsat_control.h",
        "vsat_fixed.h",
        "vsat_scurve.c",
        "vsat_params.c",
        "vsat_kin.c",
        "vsat_kin.h",
        "vsat_proto.c",
        "vsat_proto.h",
        "vsat_uart.c",
        "vsat_uart.h",
        "vsat_tables.c",
    }
    h = (tmp_path / "vsat_config.h").read_text()
    # 16 MHz / 8 / 20000 = 100 Hz (SPEC: T = 0.01 s on the ATmega64 at 16 MHz)
    assert "#define VSAT_TIMER3_TOP 19999" in h and "#define VSAT_TIMER3_CS 2 " in h
    assert "#define VSAT_ADC_MAX 8191" in h and "#define VSAT_U_MAX 255" in h
    # operating range 11.6..118 deg in counts, rounded inwards, the source values beside
    lo = int(re.search(r"#define VSAT_LIMIT_LO (\d+)", h).group(1))
    hi = int(re.search(r"#define VSAT_LIMIT_HI (\d+)", h).group(1))
    assert "11.6 deg" in h and "118 deg" in h
    from vsatctl import ElevationLinkage

    lk = ElevationLinkage(profile)
    b_lo, b_hi = (s * lk.units.bits_per_m for s in lk.operating_stroke_range_m)
    assert b_lo <= lo < b_lo + 1 and b_hi - 1 < hi <= b_hi
    p = (tmp_path / "vsat_params.c").read_text()
    # the built-in [loop]: PI 16/10, the S-curve 500 (540 down) capped 20 % below the top
    # speed ((1 - 0.2) x 2.25 x 100 = 180 per bit of headroom) with its 3-BITS governor
    assert ".kp = 1600, /* Kp = 16 */" in p and ".kit = 10, /* Ki T = 0.1 */" in p
    assert ".vmax_up = 50000" in p and ".vmax_down = 54000" in p
    assert ".gov_lead_x100 = 300" in p and ".gov_step = 800" in p and ".cap_k = 180" in p
    # the dead zone along the travel: +30 / -15 bits at 2100 BITS between its breakpoints
    assert ".has_table = 1" in p and ".dz_up_tab = { 47," in p
    src = "".join((tmp_path / f).read_text() for f in tree.files if f.endswith((".c", ".h")))
    src = re.sub(r"/\*.*?\*/", "", src, flags=re.S)  # code, not comments
    assert not re.search(r"\b(float|double|malloc|free)\b", src)


def test_generate_every_kind(profile, tmp_path):
    for kind in KIND_LAYOUT:
        fl = firmware_loop(profile, resolve_loop(profile).replace(controller=ControllerSpec(kind)))
        generate(fl, tmp_path / kind)
        assert "VSAT_KIND_" in (tmp_path / kind / "vsat_params.c").read_text()


def test_bad_loop_is_one_clear_error(profile):
    from vsatctl.control import TrajectorySpec
    from vsatctl.errors import ConfigError

    with pytest.raises(ConfigError, match="whole number of BITS"):
        firmware_loop(
            profile, resolve_loop(profile).replace(trajectory=TrajectorySpec(350.5, 350.0))
        )
    with pytest.raises(ConfigError, match="multiple of 1/10000"):
        firmware_loop(
            profile, resolve_loop(profile).replace(controller=ControllerSpec("pi", acc_limit=1e-5))
        )
    odd = profile.replace(controller={"period_s": 0.0123})
    with pytest.raises(ConfigError, match="whole control rate"):
        firmware_loop(odd)


@needs_avr
@pytest.mark.parametrize("kind", list(KIND_LAYOUT))
def test_build_every_kind_without_warnings(kind, profile, tmp_path):
    fl = firmware_loop(profile, resolve_loop(profile).replace(controller=ControllerSpec(kind)))
    res = build(fl, tmp_path)  # -Wall -Wextra -Werror
    assert res.warnings == 0 and res.elf.exists()
    assert res.flash_bytes <= 32 * 1024 and res.ram_bytes <= 2048
    # no floating-point or heap routine is linked in
    syms = subprocess.run(["avr-nm", str(res.elf)], capture_output=True, text=True).stdout
    assert not re.search(r"\b(__addsf3|__mulsf3|__divsf3|__fixsfsi|malloc)\b", syms)


@needs_avr
def test_build_budgets_and_json(profile, tmp_path, capsys):
    code, out, _ = cli(["firmware", "build", "--out", str(tmp_path), "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    # issue 26: the budgets are 32 KiB flash, 2 KiB RAM (issue 16 had 16 KiB, 1 KiB)
    assert 0 < d["flash_bytes"] <= 32768 and 0 < d["ram_bytes"] <= 2048
    assert d["flash_pct"] == pytest.approx(100 * d["flash_bytes"] / 65536)
    assert d["ram_pct"] == pytest.approx(100 * d["ram_bytes"] / 4096)
    assert d["warnings"] == 0
    # the same numbers as avr-size reports
    size = (
        subprocess.run(
            ["avr-size", str(tmp_path / "vsat.elf")], capture_output=True, text=True, check=True
        )
        .stdout.splitlines()[1]
        .split()
    )
    assert d["flash_bytes"] == int(size[0]) + int(size[1])
    assert d["ram_bytes"] == int(size[1]) + int(size[2])


@needs_avr
def test_build_over_budget_fails_clearly(profile, tmp_path, capsys):
    small = profile.replace(firmware={"flash_budget_bytes": 2000, "ram_budget_bytes": 100})
    with pytest.raises(BudgetError, match=r"flash \d+ B > budget 2000 B; RAM \d+ B > budget 100"):
        build(firmware_loop(small), tmp_path)
    toml = tmp_path / "small.toml"
    code, _, _ = cli(["profile", "export", str(toml)], capsys)
    assert code == 0
    toml.write_text(
        toml.read_text().replace("flash_budget_bytes = 32768", "flash_budget_bytes = 2000")
    )
    code, out, err = cli(
        ["firmware", "build", "--profile", str(toml), "--out", str(tmp_path / "b")], capsys
    )
    assert code == 2 and "over budget" in err and err.count("\n") == 1


@needs_avr
@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_generated_makefile_builds(profile, tmp_path, capsys):
    code, out, _ = cli(["firmware", "generate", "--out", str(tmp_path)], capsys)
    assert code == 0 and "make -C" in out
    r = subprocess.run(["make", "-C", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "warning" not in r.stderr and (tmp_path / "vsat.hex").exists()


def test_missing_toolchain_is_one_line(tmp_path):
    env = {**os.environ, "PATH": str(tmp_path)}  # no avr-gcc, no cc
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", "firmware", "build", "--out", str(tmp_path / "fw")],
        capture_output=True,
        text=True,
        env=env,
        cwd=Path(__file__).parent,
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1
    assert "gcc-avr avr-libc binutils-avr" in r.stderr


def test_generate_json_and_bad_out(tmp_path, capsys):
    code, out, _ = cli(["firmware", "generate", "--out", str(tmp_path / "g"), "--json"], capsys)
    assert code == 0 and "vsat_control.c" in json.loads(out)["files"]
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = cli(["firmware", "generate", "--out", str(blocker / "sub")], capsys)
    assert code == 2 and "cannot create" in err
