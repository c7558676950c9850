"""PIL: the AVR ELF on simavr in closed loop with the simulator's plant, against
``vsatctl simulate --fixed-point`` of the same move."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from vsatctl.cli.main import main
from vsatctl.firmware.pil import CAUSES, run_pil
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, simavr_flags

try:
    avr_tools()
    simavr_flags()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)


@pytest.fixture(scope="module")
def bench(profile, tmp_path_factory):
    """The benchmark move of the issue (1000 -> 4000 BITS, 15 s)."""
    return run_pil(profile, 1000, 4000, out_dir=tmp_path_factory.mktemp("fw"))


def cli(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_benchmark_move_on_the_emulated_mcu(bench):
    d = bench.to_dict()
    assert d["periods"] == 1501
    assert "atmega128" in d["emulated_mcu"]
    # the AVR build computes exactly what the host build of the same core computes from the
    # same sensor readings (SPI in, PWM compare + DIR out, the ISR once per period)
    assert d["max_abs_diff_u_vs_host_core_bits"] == 0
    # against the Python simulation (its fixed point is the firmware's exact integer
    # arithmetic): identical over the whole move, positions and commands (issue 16 done-when;
    # before the exact fixed point an exact half the float blocks misrounded gave 1 BITS)
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["first_divergence"] is None
    # the move itself: PI 2.4/5 + trapezoid 350 + correction 1.5 reaches the target
    assert d["metrics"]["final_bits"] == 4000
    # timing and memory (issue 16 done-when: CPU load < 10 %)
    assert 0 < d["isr_cycles_min"] <= d["isr_cycles_max"]
    assert d["cpu_load_pct"] == pytest.approx(100 * d["isr_cycles_max"] / 160_000)
    assert d["cpu_load_pct"] < 10
    assert 0 < d["stack_high_water_bytes"] < 4096 - d["ram_bytes"]
    assert d["flash_bytes"] <= 32768 and d["ram_bytes"] <= 2048


@pytest.mark.parametrize("start,target", [(1000, 1100), (4000, 1000), (3000, 3000)])
def test_moves_bit_exact(profile, start, target, tmp_path):
    """A 100-BITS move, a long move down (catches a DIR sign error) and a hold: identical to
    the simulation period by period, positions and commands."""
    r = run_pil(profile, start, target, out_dir=tmp_path)
    assert r.max_abs_diff_bits == 0
    n = r.compared_periods  # up to the first park of the in-position gate (issue 26)
    assert n > 0 and np.array_equal(r.u_applied_bits[:n], r.sim_u_applied_bits[:n])
    assert r.first_divergence is None
    # then quiet at rest: the drive is 0 and the antenna stays on the target
    assert not np.any(r.u_applied_bits[n:])
    assert n == len(r.position_bits) or np.ptp(r.position_bits[n:]) == 0


def test_past_the_limit_the_firmware_never_drives_outward(profile, linkage, tmp_path):
    """A move onto the upper operating limit: where the antenna overshoots past it the
    firmware cuts the outward drive (the one designed difference from the simulation)."""
    from vsatctl.firmware.params import firmware_loop

    hi = firmware_loop(profile).limit_hi
    r = run_pil(profile, 7000, hi, out_dir=tmp_path, duration_s=5.0)
    past = r.position_bits > hi
    assert np.all(r.u_applied_bits[past] <= 0)
    if r.first_divergence:
        assert r.first_divergence["cause"] == "operating limit"
        assert r.first_divergence["explanation"] == CAUSES["operating limit"]


def test_cli_pil_json_csv_plot_and_simulate_equivalence(tmp_path, capsys):
    c, p = tmp_path / "pil.csv", tmp_path / "pil.png"
    code, out, _ = cli(
        [
            "firmware",
            "pil",
            "--from",
            "1000",
            "--to",
            "1100",
            "--json",
            "--csv",
            str(c),
            "--plot",
            str(p),
            "--out",
            str(tmp_path / "fw"),
        ],
        capsys,
    )
    assert code == 0
    d = json.loads(out)
    for key in (
        "max_abs_diff_bits",
        "isr_cycles_min",
        "isr_cycles_max",
        "cpu_load_pct",
        "flash_bytes",
        "ram_bytes",
        "stack_high_water_bytes",
        "emulated_mcu",
        "metrics",
    ):
        assert key in d
    assert d["max_abs_diff_bits"] == 0 and p.stat().st_size > 1000
    rows = list(csv.DictReader(c.open()))
    assert len(rows) == d["periods"]
    # the comparison is the CLI's own simulate --fixed-point of the printed command
    sim_csv = tmp_path / "sim.csv"
    code, _, _ = cli([*d["compared_with"].split()[1:], "--csv", str(sim_csv)], capsys)
    assert code == 0
    sim = list(csv.DictReader(sim_csv.open()))
    assert [float(r["position_bits"]) for r in sim] == [float(r["position_bits"]) for r in rows]


def test_cli_pil_bad_input(capsys):
    code, _, err = cli(["firmware", "pil", "--from", "1000", "--to", "9000"], capsys)
    assert code == 2 and "target_bits must be within" in err and err.count("\n") == 1
    code, _, err = cli(["firmware", "pil", "--from", "1000", "--to", "4000.5"], capsys)
    assert code == 2 and "whole number of BITS" in err


def test_cpu_budget_fails_clearly(profile, tmp_path, capsys):
    toml = tmp_path / "tight.toml"
    assert cli(["profile", "export", str(toml)], capsys)[0] == 0
    toml.write_text(toml.read_text().replace("cpu_budget_pct = 10.0", "cpu_budget_pct = 1.0"))
    code, out, err = cli(
        [
            "firmware",
            "pil",
            "--from",
            "1000",
            "--to",
            "1100",
            "--duration",
            "1",
            "--profile",
            str(toml),
            "--out",
            str(tmp_path / "fw"),
        ],
        capsys,
    )
    assert code == 2 and "cpu_budget_pct 1 %" in err
