"""Issue 28: one resolved loop from the profile to the kernel, the daemon and the C.

A ``[loop]`` key reaches every consumer through :func:`vsatctl.loop.resolve_loop` alone: the
firmware generated from a profile with each key changed differs in its code (comments aside),
and a Kp change shows in the kernel's columns, the daemon's loop and the C's integers.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from vsatctl import load_profile
from vsatctl.control.pid import ControllerSpec, kernel_columns
from vsatctl.control.trajectory import TrajectorySpec
from vsatctl.errors import ConfigError, ProfileError
from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.loop import LOOP_BASES, ResolvedLoop, resolve_loop
from vsatctl.profile import Loop
from vsatctl.sim.run.scenario import Scenario

PROFILE = load_profile()
SRC = Path(__file__).resolve().parents[1] / "src" / "vsatctl"


def _code(fl, out: Path) -> str:
    """The generated tree's code with its comments stripped (the loop's label is in them)."""
    generate(fl, out)
    text = "".join(p.read_text() for p in sorted(out.iterdir()) if p.is_file())
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r"(?m)^#(?!define|include|if|endif|else|elif|undef|error)[^\n]*", "", text)


#: every [loop] key that the firmware runs: (the loop it is changed in, the change).  Keys that
#: need another structure (a PID's Kd, the lead, a notch, back-calculation, clamp-sum) are
#: changed within that structure.
TRAPEZOID = {"trajectory": "trapezoid", "jerk_bits_s3": None, "vmax_down_bits_s": None,
             "governor_bits": None, "governor_decel_bits_s2": None,
             "speed_margin": None}  # fmt: skip
LEAD = {"controller": "lead", "kp": None, "ki": None, "feedforward": 0.0, "anti_windup": None}
FIRMWARE_KEYS = {
    "controller": ({}, {"controller": "pid", "kd": 0.2}),
    "kp": ({}, {"kp": 15.0}),
    "ki": ({}, {"ki": 8.0}),
    "kd": ({"controller": "pid", "kd": 0.2}, {"kd": 0.3}),
    "acc_limit": ({"anti_windup": "clamp-sum", "acc_limit": 700.0}, {"acc_limit": 900.0}),
    "lead": (LEAD, {"lead": (200.0, 20.0, 300.0)}),
    # (the x100 biquad cannot tell 16 from 15 rad/s: its coefficients quantise alike)
    "notch": ({"controller": "pi-notch"}, {"notch": (10.0, 0.3)}),
    "notch_poles": ({"controller": "pi-notch"}, {"notch_poles": (25.0, 25.0)}),
    "lpf": ({"controller": "pid-lpf", "kd": 0.2}, {"lpf": (60.0, 0.7)}),
    "method": (LEAD, {"method": "tustin"}),
    "feedforward": ({}, {"feedforward": 0.5}),
    "anti_windup": ({}, {"anti_windup": "back-calculation"}),
    "kt": ({"anti_windup": "back-calculation"}, {"kt": 2.0}),
    "jerk_bits_s3": ({}, {"jerk_bits_s3": 6000.0}),
    "vmax_down_bits_s": ({}, {"vmax_down_bits_s": 450.0}),
    "governor_bits": ({}, {"governor_bits": 60.0}),
    "governor_decel_bits_s2": ({}, {"governor_decel_bits_s2": 300.0}),
    "speed_margin": ({}, {"speed_margin": 0.3}),
    # gravity through the linkage: the feed-forward's dead-zone table along the travel
    "gravity": ({}, {"gravity": "constant"}),
    "shaper": ({}, {"shaper": "zvd"}),
    "shaper_freq_hz": ({}, {"shaper_freq_hz": 2.2}),
    "shaper_zeta": ({}, {"shaper_zeta": 0.08}),
    "trajectory": ({}, TRAPEZOID),
    "vmax_bits_s": ({}, {"vmax_bits_s": 450.0}),
    "accel_bits_s2": ({}, {"accel_bits_s2": 1500.0}),
    "decel_bits_s2": (TRAPEZOID, {"decel_bits_s2": 300.0}),
    "stop_rule": (TRAPEZOID, {"stop_rule": "thesis"}),
    "stall_stop_s": ({}, {"stall_stop_s": 2.0}),
    "correction": ({}, {"correction": 1.2}),
    "deadzone": ({}, {"deadzone": False}),
}  # fmt: skip
#: [loop] keys the firmware has no use for, each with the reason
SIMULATION_ONLY = {
    "plant": "the simulated plant model, not the controller",
    "saturation": "the amplifier's clip: the firmware always limits u to +/- u_max",
    "current_limit": "the motor's current limit: hardware",
    "friction": "the actuator's friction: the plant",
    "integer_pwm": "the firmware's PWM is an integer by construction",
    "integer_bits": "the firmware reads whole counts by construction",
    "delay": "the simulated computational delay (the firmware has the real one)",
    "end_stops": "the mechanical end stops: the plant",
    "fixed_point": "the firmware computes in fixed point whatever the simulator does",
    "band_deg": "the metrics' settling band",
    "noise": "the potentiometer's noise: the sensor, not the controller",
}


def test_the_firmware_keys_and_the_simulation_only_keys_are_every_loop_key():
    assert set(FIRMWARE_KEYS) | set(SIMULATION_ONLY) == set(Loop.model_fields)
    assert not set(FIRMWARE_KEYS) & set(SIMULATION_ONLY)


@pytest.mark.parametrize("key", sorted(FIRMWARE_KEYS))
def test_every_loop_key_reaches_the_generated_c(key, tmp_path):
    base, change = FIRMWARE_KEYS[key]
    before = PROFILE.replace(loop=base)
    after = PROFILE.replace(loop={**base, **change})
    a = _code(firmware_loop(before), tmp_path / "a")
    b = _code(firmware_loop(after), tmp_path / "b")
    assert a != b, f"[loop] {key} = {change.get(key)!r} did not change the generated C"


def test_a_kp_change_reaches_the_kernel_the_daemon_and_the_c(tmp_path):
    from vsatctl.server.positioner import Positioner

    prof = PROFILE.replace(loop={"kp": 16.5})
    loop = resolve_loop(prof)
    assert loop.controller.kp == 16.5
    # the kernel: the columns the closed loop computes with
    cols = kernel_columns(loop.controller, loop.period_s, loop.scale)
    assert cols["kp"] == 16.5
    # the daemon: its scenario's controller
    assert Positioner(prof).scenario.controller.kp == 16.5
    # the C: the quantised integer (Kp x100)
    assert loop.coefficients.kp == 1650
    generate(firmware_loop(prof), tmp_path / "b")
    generate(firmware_loop(PROFILE), tmp_path / "a")
    assert ".kp = 1650," in (tmp_path / "b" / "vsat_params.c").read_text()
    assert ".kp = 1600," in (tmp_path / "a" / "vsat_params.c").read_text()  # the built-in 16


def test_the_bases():
    thesis = resolve_loop(PROFILE, "thesis")
    assert thesis.controller == ControllerSpec("pi", kp=2.4, ki=5.0)
    assert thesis.trajectory == TrajectorySpec(350.0, 350.0) and thesis.shaper is None
    assert thesis.effects == resolve_loop(PROFILE).effects  # this antenna's hardware
    bare = resolve_loop(PROFILE, "bare")
    sc = Scenario()
    assert (bare.controller, bare.trajectory, bare.effects, bare.shaper) == (
        sc.controller, sc.trajectory, sc.effects, sc.shaper
    )  # fmt: skip
    assert resolve_loop(PROFILE, "thesis", {"kp": 3.0}).controller.kp == 3.0
    with pytest.raises(ConfigError, match="loop must be one of profile, thesis, bare"):
        resolve_loop(PROFILE, "tuned")
    assert LOOP_BASES == ("profile", "thesis", "bare")


def test_the_shaper_mode_is_the_profiles_own_feedhorn():
    other = PROFILE.replace(antenna={"feedhorn_wd_rad_s": 11.0})
    sp = resolve_loop(other).shaper
    assert sp.freq_hz == pytest.approx(11.0 / (2 * 3.141592653589793))
    assert firmware_loop(other).shaper.freq_hz == sp.freq_hz


def test_a_bad_loop_names_the_profile_and_the_section():
    bad = PROFILE.replace(loop={"kd": 0.5})  # plain data: valid until resolved
    with pytest.raises(ProfileError, match=r"profile SF1200 \[loop\]: kd does not apply"):
        resolve_loop(bad)


@pytest.mark.parametrize(("key", "where"), [("trajectory_stop_rule", "stop_rule"),
                                            ("stall_stop_s", "stall_stop_s")])  # fmt: skip
def test_firmware_keys_that_duplicated_the_loop_are_refused(key, where):
    with pytest.raises(ProfileError, match=rf"firmware.{key} is no longer read.*\[loop\] {where}"):
        PROFILE.replace(firmware={key: "thesis" if key.endswith("rule") else 2.0})


def test_the_profile_module_imports_nothing_above_it():
    tree = ast.parse((SRC / "profile.py").read_text())
    own = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            own.add((node.module or "").split(".")[0])
    # pure helpers, no layer (profile_rules: the profile's own file rules, issue 30)
    assert own <= {"errors", "linkage_math", "fileio", "profile_rules", ""}, own


def test_the_loop_is_a_frozen_value():
    loop = resolve_loop(PROFILE)
    assert isinstance(loop, ResolvedLoop) and hash(loop) == hash(resolve_loop(PROFILE))
    with pytest.raises(AttributeError):
        loop.plant = "flexible"
    assert "ResolvedLoop PI Kp=16" in repr(loop) and len(repr(loop)) < 300


@pytest.mark.slow
def test_simulate_prints_the_loop_first_and_loop_thesis_is_the_thesis_loop():
    run = subprocess.run(
        [sys.executable, "-m", "vsatctl", "simulate", "--loop", "thesis", "--from", "1000",
         "--to", "1100"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    first = run.stdout.splitlines()[0]
    assert first.startswith("loop: PI Kp=2.4 Ki=5, trapezoid"), first
    bad = subprocess.run([sys.executable, "-m", "vsatctl", "simulate", "--loop", "x"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2 and "loop must be one of profile, thesis, bare" in bad.stderr
    assert "Traceback" not in bad.stderr
