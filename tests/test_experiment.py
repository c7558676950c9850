"""``vsatctl experiment``: the thesis's identification procedures run on the emulated
controller through its serial protocol; the identified values against the profile's
(the emulated antenna is the profile's actuator model with its dead zone, correction 1)."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from vsatctl.cli.main import main
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, simavr_flags
from vsatctl.ident import read_log

try:
    avr_tools()
    simavr_flags()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

from test_firmware_wire_helpers import served  # noqa: E402


@pytest.fixture(scope="module")
def port(profile, tmp_path_factory):
    with served(profile, tmp_path_factory.mktemp("fw")) as (path, _):
        yield path


def run(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_openloop_recovers_c_and_a_within_5_percent(port, profile, tmp_path, capsys):
    mine = tmp_path / "mine.toml"
    code, out, err = run(
        ["experiment", "openloop", "--port", port, "--pwm", "150,200", "--out-dir",
         str(tmp_path), "--write-profile", str(mine), "--json"],
        capsys,
    )  # fmt: skip
    assert code in (0, None), err
    d = json.loads(out)
    c0, a0 = profile.actuator.model_gain_c, profile.actuator.model_pole_a_per_s
    assert abs(d["c"] / c0 - 1) <= 0.05, d  # issue 17: within 5 % (measured ~0.01 %)
    assert abs(d["a_per_s"] / a0 - 1) <= 0.05, d  # (measured ~0.5 %)
    written = tomllib.loads(mine.read_text())
    assert abs(written["actuator"]["model_gain_c"] - d["c"]) < 1e-3
    # the logs are the CSV `vsatctl identify openloop` reads directly, with the safe stop
    for p in d["logs"]:
        log = read_log(p, ["position_bits", "u_bits"])
        u = log["u_bits"]
        assert np.max(np.abs(u)) in (150, 200)
        assert log["position_bits"].max() < profile_limit_hi(profile)
    # `vsatctl identify openloop` on the same logs fits the raw PWM (thesis Table 3-3):
    # c absorbs the dead zone, c (1 - 30 / Amp) = 1.2 .. 1.275
    code, out, err = run(["identify", "openloop", *d["logs"], "--json"], capsys)
    assert code in (0, None), err
    raw = json.loads(out)
    assert 0.78 * c0 < raw["c"] < 0.87 * c0


def profile_limit_hi(profile):
    from vsatctl.firmware.params import firmware_loop

    return firmware_loop(profile).limit_hi


def test_openloop_safe_stop_before_the_limit(port, profile, tmp_path, capsys):
    """A long step: the firmware itself stops the PWM before the operating limit."""
    from vsatctl.firmware.params import firmware_loop
    from vsatctl.firmware.wire import wire_params

    code, out, err = run(
        ["experiment", "openloop", "--port", port, "--pwm", "255", "--step-duration", "60",
         "--out-dir", str(tmp_path), "--json"],
        capsys,
    )  # fmt: skip
    assert code in (0, None), err
    log = read_log(json.loads(out)["logs"][0], ["position_bits", "u_bits", "flags"])
    fl = firmware_loop(profile)
    w = wire_params(fl)
    stopped = (log["flags"].astype(int) & 0x08) != 0
    assert stopped.any()
    k = int(np.argmax(stopped))
    assert log["u_bits"][k] == 0 and log["position_bits"][k - 1] < w.open_loop_hi
    assert log["position_bits"].max() < fl.limit_hi  # never past the operating limit


def test_deadzone_recovers_the_profile_dead_zone(port, profile, tmp_path, capsys):
    mine = tmp_path / "dz.toml"
    code, out, err = run(
        ["experiment", "deadzone", "--port", port, "--out-dir", str(tmp_path),
         "--write-profile", str(mine), "--json"],
        capsys,
    )  # fmt: skip
    assert code in (0, None), err
    d = json.loads(out)
    fr = profile.friction
    # the identification issue's resolution: Kp x 1 count = 0.5 bits
    assert abs(d["up_bits"] - fr.deadzone_up_bits) <= 1.0, d
    assert abs(d["down_bits"] - fr.deadzone_down_bits) <= 1.0, d
    assert tomllib.loads(mine.read_text())["friction"]["deadzone_up_bits"] == d["up_bits"]
    code, out, err = run(["identify", "deadzone", *d["logs"], "--json"], capsys)
    assert code in (0, None), err


def test_impulse_runs_and_fits_the_pulse(port, profile, tmp_path, capsys):
    code, out, err = run(
        ["experiment", "impulse", "--port", port, "--out-dir", str(tmp_path), "--json"], capsys
    )
    assert code in (0, None), err
    d = json.loads(out)
    assert abs(d["c"] / profile.actuator.model_gain_c - 1) <= 0.05


@pytest.mark.parametrize(
    "args, word",
    [
        (["openloop", "--pwm", "0"], "--pwm"),
        (["openloop", "--pwm", "300"], "--pwm"),
        (["deadzone", "--kp", "-1"], "--kp"),
        (["impulse", "--width", "0"], "--width"),
    ],
)
def test_bad_input_one_line_exit_2(port, tmp_path, capsys, args, word):
    code, _, err = run(["experiment", *args, "--port", port, "--out-dir", str(tmp_path)], capsys)
    assert code == 2 and word in err and len(err.strip().splitlines()) == 1
