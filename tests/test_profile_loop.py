"""The profile's [loop] (every command's default loop) and [dynamics] sections (issue 13)."""

import dataclasses
import math
import tomllib

import pytest

from vsatctl import ProfileError
from vsatctl.control.pid import ControllerSpec
from vsatctl.control.trajectory import TrajectorySpec
from vsatctl.loop import ResolvedLoop, resolve_loop
from vsatctl.plant.effects import HardwareEffects
from vsatctl.profile import Loop, builtin_profile_text, profile_from_dict
from vsatctl.sim.run.scenario import Scenario


def test_builtin_loop_is_the_beyond_pi_loop(profile):
    # issue 14: the built-in [loop] is the beyond-PI loop, planned within the actuator
    # (issue 24; benchmarks/bench_boresight.py measures its targets): PI 16/10, feed-forward 1,
    # conditional integration, S-curve 500 (540 down) / 2000 / 8000 capped 20 % below the
    # top speed at the reading, a 3-BITS following-error governor, MZV at zeta 0.05
    f = resolve_loop(profile).scenario_fields()
    assert f["controller"] == ControllerSpec(
        "pi", kp=16.0, ki=10.0, feedforward=1.0, anti_windup="conditional"
    )
    assert f["trajectory"] == TrajectorySpec(
        500.0, 2000.0, shape="scurve", jerk_bits_s3=8000.0, vmax_down_bits_s=540.0,
        governor_bits=3.0, governor_decel_bits_s2=800.0, speed_margin=0.2,
    )  # fmt: skip
    assert (f["shaper"].kind, f["shaper"].zeta) == ("mzv", 0.05)
    # at the feedhorn's identified 16 rad/s mode
    assert f["shaper"].freq_hz == pytest.approx(profile.antenna.feedhorn_wd_rad_s / (2 * math.pi))
    assert f["plant"] == "actuator"
    assert f["effects"] == HardwareEffects(correction=1.5, gravity="linkage")
    assert Scenario(**f).effects.correction == 1.5
    # the thesis's tuned loop (SPEC 10 / thesis 4.3) stays one call away, on this antenna's
    # plant and effects
    tuned = resolve_loop(profile, "thesis")
    assert tuned.controller == ControllerSpec("pi", kp=2.4, ki=5.0)
    assert tuned.trajectory == TrajectorySpec(350.0, 350.0)
    assert tuned.shaper is None and tuned.effects == f["effects"]
    # [server] holds no second loop: its first-release loop keys are refused, naming [loop]
    from vsatctl.errors import ProfileError
    from vsatctl.profile import profile_from_dict

    data = profile.model_dump()
    data["server"]["controller_kp"] = 3.0
    with pytest.raises(ProfileError, match=r"server.controller_kp is no longer read.*\[loop\] kp"):
        profile_from_dict(data)


def test_loop_field_names_are_those_of_the_specs():
    names = set()
    for cls in (ControllerSpec, TrajectorySpec, HardwareEffects, ResolvedLoop):
        names |= {f.name for f in dataclasses.fields(cls)}
    # the shaper's mode: ShaperSpec's fields under "shaper_" (Scenario's "shaper" is its kind)
    from vsatctl.control.shaper import ShaperSpec

    names |= {"shaper_" + f.name for f in dataclasses.fields(ShaperSpec)}
    # "controller" and "trajectory" are Scenario's; band_deg is the metrics' absolute band
    assert set(Loop.model_fields) - {"band_deg"} <= names


def test_builtin_dynamics_and_wind_fields(profile):
    d = profile.dynamics
    assert (d.moment_arm, d.deadzone_position_bits, d.back_drivable) == ("lagrange", 2100.0, False)
    assert d.holding_force_n == 5560.0  # = KM x current_max_a (assumption)
    assert (profile.disturbance.wind_lever_m, profile.disturbance.wind_model) == (0.14, "physical")
    text = builtin_profile_text()
    for key in ("holding_force_n", "wind_lever_m"):  # marked assumptions in the TOML
        before = text[: text.index(f"\n{key} =")]
        assert "ASSUMPTION" in before[before.rindex("\n\n") :] or "ASSUMPTION" in before[-400:]


def test_a_profile_without_the_new_sections_loads_with_the_builtin_defaults(profile):
    data = tomllib.loads(builtin_profile_text())
    for section in ("loop", "dynamics"):
        del data[section]
    for key in ("wind_lever_m", "wind_model"):
        del data["disturbance"][key]
    p = profile_from_dict(data, source="old.toml")
    # an old profile (of another antenna, maybe) gets the thesis's tuned loop, the [loop]
    # model's defaults -- not the SF1200's beyond-PI gains, tuned for this antenna only
    old = resolve_loop(p).scenario_fields()
    assert old["controller"] == ControllerSpec("pi", kp=2.4, ki=5.0)
    assert old["trajectory"] == TrajectorySpec(350.0, 350.0) and old["shaper"] is None
    assert old["effects"] == resolve_loop(profile).effects
    assert p.dynamics == profile.dynamics
    assert p.disturbance == profile.disturbance


@pytest.mark.parametrize(
    ("section", "changes", "message"),
    [
        ("loop", {"controller": "pd"}, "loop.controller"),
        ("loop", {"kp": -1.0}, "kp must be a finite number >= 0"),
        ("loop", {"kd": 0.5}, "kd does not apply to a pi controller"),
        ("loop", {"trajectory": "s-curve"}, "loop.trajectory"),
        ("loop", {"vmax_bits_s": 0.0}, "vmax_bits_s must be within"),
        ("loop", {"gravity": "on"}, "loop.gravity"),
        ("loop", {"correction": 20.0}, "correction must be within 0.1..10"),
        ("loop", {"plant": "rigid"}, "loop.plant"),
        ("loop", {"stall_stop_s": -1.0}, "stall_stop_s must be within"),
        ("dynamics", {"moment_arm": "newton"}, "'lagrange' or 'thesis-eq-3.18'"),
        ("dynamics", {"deadzone_position_bits": 8000.0}, "must lie in the operating range"),
        ("dynamics", {"holding_force_n": 0.0}, "dynamics.holding_force_n"),
        ("dynamics", {"back_drivable": "maybe"}, "dynamics.back_drivable"),
        ("disturbance", {"wind_lever_m": 9.0}, "disturbance.wind_lever_m"),
        ("disturbance", {"wind_model": "gust"}, "'physical' or 'thesis-4.13'"),
    ],
)
def test_bad_fields_are_named_with_the_reason(profile, section, changes, message):
    # the profile is plain data: a [loop] whose values do not make a loop is refused when it
    # is resolved (every command resolves it first), naming the profile and [loop]
    with pytest.raises(ProfileError, match=message):
        resolve_loop(profile.replace(**{section: changes}))


def test_loop_variants_build_their_specs(profile):
    p = profile.replace(loop={"controller": "pid", "kd": 0.3, "trajectory": "none"})
    f = resolve_loop(p).scenario_fields()
    assert f["controller"].kind == "pid" and f["controller"].kd == 0.3
    assert f["trajectory"] is None
    assert "kd" not in profile.to_dict()["loop"]  # unset optional fields are left out
