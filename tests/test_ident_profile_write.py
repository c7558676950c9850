"""`--write-profile`: a copy of the profile with identified values that loads (issue 5)."""

import pytest

from vsatctl import ConfigError, ProfileError, load_profile
from vsatctl.ident import write_identified_profile
from vsatctl.ident.profile_write import edit_toml_text, toml_float
from vsatctl.profile import builtin_profile_text

UPDATES = {
    "actuator": {"model_gain_c": 1.4533, "model_pole_a_per_s": 17.47},
    "friction": {"deadzone_up_bits": 28.0, "deadzone_down_bits": -14.0},
    "antenna": {"feedhorn_wd_rad_s": 15.98, "feedhorn_zeta": 0.0141},
}


def test_the_copy_of_the_builtin_profile_keeps_its_comments_and_loads(tmp_path):
    out = tmp_path / "id.toml"
    p = write_identified_profile(out, UPDATES, note="identified from test logs")
    assert p.actuator.model_gain_c == 1.4533 and p.actuator.model_pole_a_per_s == 17.47
    assert (p.friction.deadzone_up_bits, p.friction.deadzone_down_bits) == (28.0, -14.0)
    assert (p.antenna.feedhorn_wd_rad_s, p.antenna.feedhorn_zeta) == (15.98, 0.0141)
    assert load_profile(out) == p
    text = out.read_text()
    assert text.startswith("# identified from test logs\n# vsatctl antenna profile")
    line = next(x for x in text.splitlines() if x.startswith("model_gain_c"))
    orig = next(x for x in builtin_profile_text().splitlines() if x.startswith("model_gain_c"))
    assert line.startswith("model_gain_c = 1.4533 ") and line.index("#") == orig.index("#")
    # every other line is unchanged
    before, after = builtin_profile_text().splitlines(), text.splitlines()[1:]
    changed = [b for b, a in zip(before, after, strict=True) if a != b]
    assert len(changed) == 6
    # unchanged fields stay what they were
    assert p.actuator.effective_mass_kg == load_profile().actuator.effective_mass_kg


def test_a_custom_base_profile_is_copied(tmp_path):
    base = tmp_path / "mine.toml"
    base.write_text(builtin_profile_text().replace('name = "SF1200"', 'name = "MINE"'))
    p = write_identified_profile(tmp_path / "a.toml", UPDATES, base=base)
    assert p.name == "MINE" and p.actuator.model_gain_c == 1.4533
    with pytest.raises(ProfileError, match="file not found"):
        write_identified_profile(tmp_path / "b.toml", UPDATES, base=tmp_path / "none.toml")


def test_dotted_keys_fall_back_to_clean_toml(tmp_path):
    import tomllib

    data = tomllib.loads(builtin_profile_text())
    lines = []
    for section, fields in data.items():
        for k, v in fields.items():
            val = (
                f'"{v}"'
                if isinstance(v, str)
                else str(v).lower()
                if isinstance(v, bool)
                else repr(v)
            )
            lines.append(f"{section}.{k} = {val}")
    dotted = tmp_path / "dotted.toml"
    dotted.write_text("\n".join(lines) + "\n")
    assert load_profile(dotted).name == "SF1200"
    p = write_identified_profile(tmp_path / "c.toml", UPDATES, base=dotted)
    assert p.actuator.model_gain_c == 1.4533
    assert "[actuator]" in (tmp_path / "c.toml").read_text()


def test_an_inadmissible_identified_value_is_not_written(tmp_path):
    out = tmp_path / "bad.toml"
    with pytest.raises(ProfileError, match="deadzone_down_bits.*was not written"):
        write_identified_profile(out, {"friction": {"deadzone_down_bits": 5.0}})
    assert not out.exists()


def test_an_existing_file_needs_force(tmp_path):
    out = tmp_path / "x.toml"
    out.write_text("keep")
    with pytest.raises(ConfigError, match="--force"):
        write_identified_profile(out, UPDATES)
    assert out.read_text() == "keep"
    write_identified_profile(out, UPDATES, force=True)
    assert load_profile(out).antenna.feedhorn_zeta == 0.0141
    with pytest.raises(ConfigError, match="directory"):
        write_identified_profile(tmp_path, UPDATES)


@pytest.mark.parametrize(
    "value, text",
    [
        (20.0, "20.0"),
        (1.45333333, "1.45333"),
        (218547.4, "218547.0"),
        (1e-7, "1.0e-7"),
        (-15, "-15.0"),
    ],
)
def test_floats_are_written_as_toml_floats(value, text):
    assert toml_float(value) == text


def test_edit_reports_keys_it_cannot_find():
    _, missing = edit_toml_text("[a]\nx = 1\n", {"a": {"x": 2.0, "y": 1.0}, "b": {"x": 1.0}})
    assert missing == ["a.y", "b.x"]
