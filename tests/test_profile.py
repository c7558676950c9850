"""Profile loading and validation (SPEC 2)."""

import tomllib

import pytest

from vsatctl import ProfileError, load_profile
from vsatctl.profile import builtin_profile_text


def test_builtin_profile_has_every_spec_section_2_value(profile):
    # SPEC 2 table, exact values.
    lk, act, fr, an = profile.linkage, profile.actuator, profile.friction, profile.antenna
    assert (lk.fixed_link_m, lk.fixed_link_angle_deg, lk.crank_m, lk.actuator_chassis_m) == (
        0.4767,
        7.83,
        0.1176,
        0.3926,
    )
    assert (lk.stroke_max_m, lk.point_angle_deg, lk.crank_reflector_angle_deg) == (
        0.2032,
        129.81,
        12.36,
    )
    assert (profile.limits.elevation_min_deg, profile.limits.elevation_max_deg) == (11.6, 118.0)
    assert profile.amplifier.gain_v_per_bit == 0.0468
    assert (act.thrust_constant_n_per_a, act.armature_resistance_ohm) == (556.0, 3.2)
    assert (act.model_gain_c, act.model_pole_a_per_s) == (1.5, 20.0)
    assert (act.effective_mass_kg, act.effective_damping_n_s_per_m) == (10945.0, 218900.0)
    assert act.gravity_corr_m_s2 == 0.0115
    assert (fr.deadzone_up_bits, fr.deadzone_down_bits, fr.coulomb_n) == (30.0, -15.0, 115.0)
    assert (an.mass_kg, an.moving_mass_kg, an.radius_m) == (36.0, 9.0, 0.14)
    assert (an.feedhorn_wd_rad_s, an.feedhorn_zeta, an.feedhorn_zeta_motion) == (16.0, 0.0133, 0.05)
    assert profile.controller.period_s == 0.01
    assert profile.sensor.counts_per_in == 1024.0
    assert (profile.limits.u_max_bits, profile.limits.current_max_a) == (255, 10.0)


def test_the_actuator_model_is_consistent_with_the_physical_constants(profile):
    # SPEC 5.1: c a = KM Kamp Kin Kpot / (Rm Jeq) ~ 30 and a = Beq / Jeq = 20 (tolerance 0.5 %).
    act = profile.actuator
    ca = (
        act.thrust_constant_n_per_a
        * profile.amplifier.gain_v_per_bit
        * 100
        / 2.54
        * profile.sensor.counts_per_in
        / (act.armature_resistance_ohm * act.effective_mass_kg)
    )
    assert ca == pytest.approx(act.model_gain_c * act.model_pole_a_per_s, rel=0.005)
    assert act.effective_damping_n_s_per_m / act.effective_mass_kg == pytest.approx(20, rel=0.005)


def test_profile_is_immutable(profile):
    with pytest.raises(Exception, match="frozen"):
        profile.linkage.crank_m = 1.0


def test_replace_returns_a_validated_copy(profile):
    p2 = profile.replace(actuator={"model_gain_c": 1.4})
    assert p2.actuator.model_gain_c == 1.4 and profile.actuator.model_gain_c == 1.5
    with pytest.raises(ProfileError, match="actuator.model_gain_c"):
        profile.replace(actuator={"model_gain_c": -1})


def _write(tmp_path, mutate):
    data = tomllib.loads(builtin_profile_text())
    mutate(data)
    lines = []
    for section, fields in data.items():
        lines.append(f"[{section}]")
        for k, v in fields.items():
            lines.append(f"{k} = {v!r}".replace("'", '"') if isinstance(v, str) else f"{k} = {v}")
    p = tmp_path / "p.toml"
    text = "\n".join(lines).replace("= True", "= true").replace("= False", "= false")
    p.write_text(text + "\n")
    return p


def _set(section, key, value):
    def m(d):
        d[section][key] = value

    return m


def _del(section, key):
    def m(d):
        del d[section][key]

    return m


BAD = [
    (_set("linkage", "crank_m", -0.1), r"linkage\.crank_m.*greater than 0"),
    (_set("linkage", "crank_m", "long"), r"linkage\.crank_m.*number"),
    (_del("actuator", "model_gain_c"), r"missing field actuator\.model_gain_c"),
    (_set("actuator", "colour", 3), r"unknown field actuator\.colour"),
    (_set("limits", "elevation_max_deg", 10.0), r"elevation_min_deg .* must be below"),
    (_set("limits", "elevation_max_deg", 150.0), r"elevation_max_deg = 150 .*lock"),
    (_set("limits", "elevation_min_deg", 5.0), r"elevation_min_deg = 5 .*usable stroke"),
    (_set("linkage", "actuator_chassis_m", 0.7), r"actuator_chassis_m"),
    (_set("linkage", "actuator_chassis_m", 0.2), r"does not close"),
    (
        _set("friction", "deadzone_down_bits", 15.0),
        r"friction\.deadzone_down_bits.*less than or equal to 0",
    ),
    (_set("antenna", "feedhorn_zeta", 1.5), r"antenna\.feedhorn_zeta"),
    (_set("controller", "period_s", 0.0), r"controller\.period_s"),
    (_set("linkage", "stroke_max_m", 0.1), r"elevation_max_deg = 118 .*stroke_max_m 0\.1"),
    (_set("linkage", "crank_m", float("nan")), r"linkage\.crank_m.*finite"),
    (_set("limits", "u_max_bits", 2.5), r"limits\.u_max_bits"),
]


@pytest.mark.parametrize("mutate, message", BAD, ids=[m for _, m in BAD])
def test_bad_profiles_are_reported_by_dotted_name(tmp_path, mutate, message):
    path = _write(tmp_path, mutate)
    with pytest.raises(ProfileError, match=message):
        load_profile(path)


def test_written_unmodified_profile_loads(tmp_path):
    assert load_profile(_write(tmp_path, lambda d: None)).name == "SF1200"


def test_missing_file_invalid_toml_and_directory(tmp_path):
    with pytest.raises(ProfileError, match="file not found"):
        load_profile(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[linkage\ncrank_m = ")
    with pytest.raises(ProfileError, match="invalid TOML"):
        load_profile(bad)
    with pytest.raises(ProfileError, match="directory"):
        load_profile(tmp_path)
