"""Write a copy of a profile with identified values (``--write-profile OUT.toml``).

The copy is made from the profile's own text (the built-in one, or the ``--profile`` file), and
each identified value replaces the value of its key inside its ``[section]``, keeping the
comments and the layout.  Should a key not be found as a plain ``key = value`` line (a
hand-written profile using dotted keys or inline tables), the whole profile is written as clean
TOML instead.  Either way the result is validated exactly as :func:`vsatctl.load_profile` does
before anything is written.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

from ..errors import ConfigError, ProfileError
from ..fileio import read_bounded_text, write_text_atomic
from ..profile import Profile, builtin_profile_text, load_profile, profile_from_toml

Updates = Mapping[str, Mapping[str, float]]

_SECTION = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")


def toml_float(value: float) -> str:
    """A TOML float literal with 6 significant digits (``20.0``, ``1.4533``, ``218547.0``)."""
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"cannot write the non-finite value {v!r} into a profile")
    text = f"{v:.6g}"
    if "e" in text:
        mant, exp = text.split("e")
        mant = mant if "." in mant else mant + ".0"
        return f"{mant}e{int(exp)}"
    return text if "." in text else text + ".0"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return toml_float(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ConfigError(f"cannot write {v!r} into a profile")


def dump_toml(data: Mapping[str, Mapping[str, object]], header: str = "") -> str:
    """Clean TOML for a two-level profile dict (sections of scalars)."""
    out = [header.rstrip("\n")] if header else []
    # top-level keys (a profile's defaults = [...]) come before the first table
    out.extend(f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, Mapping))
    for section, fields in data.items():
        if not isinstance(fields, Mapping):
            continue
        out.append(f"\n[{section}]")
        out.extend(f"{k} = {_toml_value(v)}" for k, v in fields.items())
    return "\n".join(out).lstrip("\n") + "\n"


def edit_toml_text(text: str, updates: Updates) -> tuple[str, list[str]]:
    """Replace ``key = value`` inside ``[section]`` for every update, keeping comments.

    Returns the new text and the dotted keys that were not found.
    """
    lines = text.splitlines(keepends=True)
    missing = []
    for section, fields in updates.items():
        for key, value in fields.items():
            pat = re.compile(rf"^(\s*{re.escape(key)}\s*=\s*)([^#\r\n]*?)(\s*(#.*)?)(\r?\n)?$")
            current = None
            done = False
            for i, line in enumerate(lines):
                m = _SECTION.match(line)
                if m:
                    current = m.group(1).strip()
                    continue
                if current != section:
                    continue
                mm = pat.match(line)
                if mm:
                    old = mm.group(2)
                    new = toml_float(value)
                    # keep the comment column where it was when the new value fits
                    pad = mm.group(3)
                    if pad.strip().startswith("#") and len(new) != len(old):
                        spaces = len(pad) - len(pad.lstrip())
                        spaces = max(1, spaces + len(old) - len(new))
                        pad = " " * spaces + pad.lstrip()
                    lines[i] = mm.group(1) + new + pad + (mm.group(5) or "")
                    done = True
                    break
            if not done:
                missing.append(f"{section}.{key}")
    return "".join(lines), missing


def write_identified_profile(
    out: str | Path,
    updates: Updates,
    *,
    base: str | Path | None = None,
    note: str = "",
    force: bool = False,
) -> Profile:
    """Write a copy of ``base`` (default: the built-in profile) with ``updates`` applied.

    Parameters
    ----------
    out : path
        The TOML file to write.
    updates : {section: {key: value}}
        Identified values, e.g. ``{"actuator": {"model_gain_c": 1.45}}``.
    base : path, optional
        The profile to copy (``--profile``); None copies the built-in SF1200.
    note : str
        One comment line added at the top (e.g. which command and logs identified it).
    force : bool
        Overwrite an existing ``out``.

    Returns
    -------
    Profile
        The written profile, loaded back with :func:`vsatctl.load_profile`.

    Raises
    ------
    ProfileError
        An identified value is not admitted by the profile's validation (nothing is written).
    ConfigError
        ``out`` exists (without ``force``) or is a directory.
    """
    out = Path(out)
    if out.is_dir():
        raise ConfigError(f"--write-profile {out} is a directory, expected a file path")
    if out.exists() and not force:
        raise ConfigError(f"--write-profile {out} exists; pass --force to overwrite it")
    if base is None:
        text, source = builtin_profile_text(), "SF1200 (built-in)"
    else:
        load_profile(base)  # validates, and names the problem if the base is bad
        text = read_bounded_text(base, "profile", error=ProfileError)
        source = str(base)
    text, missing = edit_toml_text(text, updates)
    header = f"# {note}\n" if note else ""
    if missing:
        data = tomllib.loads(text)
        for section, fields in updates.items():
            data.setdefault(section, {}).update({k: float(v) for k, v in fields.items()})
        text = dump_toml(data, header=f"# vsatctl profile, a copy of {source}\n{header}")
    else:
        text = header + text
    try:
        profile_from_toml(text, source=f"{out} (identified)")
    except ProfileError as err:
        raise ProfileError(f"{err}; the identified profile was not written") from None
    write_text_atomic(out, text)
    return load_profile(out)
