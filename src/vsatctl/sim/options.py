"""Build a :class:`Scenario` from flat options (the CLI's, or a scenario file's keys).

The keys are the ``vsatctl simulate`` option names with dashes as underscores, e.g.
``{"from": 1000, "to": 4000, "controller": "pi", "kp": 2.4, "trajectory": "trapezoid"}``.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from ..control.pid import ControllerSpec
from ..control.trajectory import TrajectorySpec
from ..errors import ConfigError
from ..fileio import read_toml
from ..kinematics import ElevationLinkage
from ..plant.disturbances import Disturbances
from ..plant.effects import HardwareEffects
from .scenario import Scenario

EFFECT_SWITCHES = (
    "saturation",
    "current_limit",
    "deadzone",
    "friction",
    "integer_pwm",
    "integer_bits",
    "delay",
)

OPTION_KEYS = {
    "label",
    "from",
    "to",
    "from_deg",
    "to_deg",
    "controller",
    "kp",
    "ki",
    "kd",
    "acc_limit",
    "lead",
    "notch",
    "notch_poles",
    "lpf",
    "fixed_point",
    "trajectory",
    "vmax",
    "accel",
    "decel",
    "stop_rule",
    "plant",
    "plant_dt",
    "correction",
    "stall_stop",
    "ideal",
    "gravity",
    "load_kg",
    "load_at",
    "wind",
    "gust",
    "gust_period",
    "duration",
    *EFFECT_SWITCHES,
}


def _tuple(name: str, value, counts: tuple[int, ...]) -> tuple[float, ...] | None:
    if value is None:
        return None
    if isinstance(value, str):
        parts = [p.strip() for p in value.split(",")]
        try:
            value = [float(p) for p in parts]
        except ValueError:
            raise ConfigError(
                f"{name} must be {' or '.join(map(str, counts))} comma-separated "
                f"numbers, got {value!r}"
            ) from None
    vals = tuple(float(v) for v in value)
    if len(vals) not in counts or not all(math.isfinite(v) for v in vals):
        raise ConfigError(
            f"{name} must be {' or '.join(map(str, counts))} finite numbers, got {value!r}"
        )
    return vals


BOOL_KEYS = {"fixed_point", "ideal", *EFFECT_SWITCHES}
STR_KEYS = {"label", "controller", "trajectory", "stop_rule", "plant", "gravity", "load_at"}
LIST_KEYS = {"lead", "notch", "notch_poles", "lpf"}  # "A,B" strings or lists of numbers


def _check_types(o: dict[str, Any]) -> None:
    """Each option must have its type (a scenario file can hold anything TOML can)."""
    for k, v in o.items():
        if v is None:
            continue
        if k in BOOL_KEYS:
            ok, what = isinstance(v, bool), "true or false"
        elif k in STR_KEYS:
            ok, what = isinstance(v, str), "a string"
        elif k in LIST_KEYS:
            ok = isinstance(v, str) or (
                isinstance(v, list | tuple)
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
            )
            what = "comma-separated numbers or a list of numbers"
        else:
            ok = isinstance(v, int | float) and not isinstance(v, bool)
            what = "a number"
        if not ok:
            raise ConfigError(f"{k} must be {what}, got {v!r}")


def scenario_from_options(opts: dict[str, Any], linkage: ElevationLinkage) -> Scenario:
    """Validate flat options and build the scenario (targets through inverse kinematics)."""
    unknown = set(opts) - OPTION_KEYS
    if unknown:
        raise ConfigError(
            f"unknown simulate option(s): {', '.join(sorted(unknown))}; "
            f"valid: {', '.join(sorted(OPTION_KEYS))}"
        )
    o = {k: v for k, v in opts.items() if v is not None}
    _check_types(o)
    poles = _tuple("notch_poles", o.get("notch_poles"), (1, 2))
    if poles is not None and len(poles) == 1:
        poles = (poles[0], poles[0])
    ctrl = ControllerSpec(
        kind=o.get("controller", "pi"),
        kp=o.get("kp"),
        ki=o.get("ki"),
        kd=o.get("kd"),
        acc_limit=o.get("acc_limit"),
        lead=_tuple("lead", o.get("lead"), (3,)),
        notch=_tuple("notch", o.get("notch"), (2,)),
        notch_poles=poles,
        lpf=_tuple("lpf", o.get("lpf"), (2,)),
        fixed_point=bool(o.get("fixed_point", False)),
    )
    kind = o.get("trajectory", "none")
    if kind not in ("none", "trapezoid"):
        raise ConfigError(f"trajectory must be none or trapezoid, got {kind!r}")
    traj = None
    if kind == "trapezoid":
        traj = TrajectorySpec(
            vmax_bits_s=o.get("vmax", 350.0),
            accel_bits_s2=o.get("accel", 350.0),
            decel_bits_s2=o.get("decel"),
            stop_rule=o.get("stop_rule", "exact"),
        )
    elif any(k in o for k in ("vmax", "accel", "decel")):
        raise ConfigError("--vmax/--accel/--decel need --trajectory trapezoid")
    if o.get("ideal"):
        fx = HardwareEffects.ideal().replace(correction=o.get("correction", 1.0))
        clash = [k for k in (*EFFECT_SWITCHES, "stall_stop") if o.get(k)]
        if clash or o.get("gravity", "off") != "off":
            raise ConfigError(
                f"--ideal turns every effect off; it does not go with "
                f"{', '.join('--' + c.replace('_', '-') for c in clash) or '--gravity'}"
            )
    else:
        fx = HardwareEffects(
            **{k: bool(o[k]) for k in EFFECT_SWITCHES if k in o},
            gravity=o.get("gravity", "off"),
            correction=o.get("correction", 1.0),
            stall_stop_s=o.get("stall_stop"),
        )
    dist = Disturbances(
        load_kg=o.get("load_kg", 0.0),
        load_at=o.get("load_at", "reflector"),
        wind_m_s=o.get("wind", 0.0),
        gust_m_s=o.get("gust", 0.0),
        gust_period_s=o.get("gust_period", 4.0),
    )
    common = dict(
        controller=ctrl,
        trajectory=traj,
        plant=o.get("plant", "actuator"),
        effects=fx,
        disturbances=dist,
        duration_s=o.get("duration", 15.0),
        plant_dt_s=o.get("plant_dt"),
        label=o.get("label", ""),
    )
    bits = "from" in o or "to" in o
    degs = "from_deg" in o or "to_deg" in o
    if bits and degs:
        raise ConfigError(
            "give the move in BITS (--from/--to) or in degrees (--from-deg/--to-deg), not both"
        )
    if degs:
        if not ("from_deg" in o and "to_deg" in o):
            raise ConfigError("--from-deg and --to-deg go together")
        sc = Scenario.from_degrees(o["from_deg"], o["to_deg"], linkage, **common)
    else:
        sc = Scenario(
            start_bits=float(o.get("from", 1000.0)),
            target_bits=float(o.get("to", 4000.0)),
            **common,
        )
    sc.check_range(linkage)
    return sc


def load_scenario_file(
    path: str | Path, linkage: ElevationLinkage, overrides: dict[str, Any] | None = None
) -> tuple[str, list[Scenario]]:
    """Read a scenario file: ``title``, a ``[defaults]`` table and ``[[run]]`` tables of
    simulate options.  ``overrides`` (e.g. from the command line) apply under each run."""
    p = Path(path)
    try:
        data = read_toml(p, "scenario file")
    except FileNotFoundError:
        raise ConfigError(f"scenario file {p}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"scenario file {p}: cannot read ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"scenario file {p}: invalid TOML ({err})") from None
    extra = set(data) - {"title", "defaults", "run"}
    if extra:
        raise ConfigError(
            f"scenario file {p}: unknown key(s) {', '.join(sorted(extra))}; "
            "expected title, [defaults], [[run]]"
        )
    runs, defaults = data.get("run", []), data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise ConfigError(f"scenario file {p}: defaults must be a table, not {defaults!r:.40}")
    if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
        raise ConfigError(f"scenario file {p}: run must be [[run]] tables, not {runs!r:.40}")
    if not runs:
        raise ConfigError(f"scenario file {p}: no [[run]] tables")
    base = {**(overrides or {}), **defaults}
    scenarios = []
    for i, run in enumerate(runs, 1):
        try:
            sc = scenario_from_options({**base, **run}, linkage)
        except ConfigError as err:
            raise ConfigError(f"scenario file {p}, run {i}: {err}") from None
        if not sc.label:
            sc = sc.replace(label=f"run {i}: {sc.controller.label()}")
        scenarios.append(sc)
    return str(data.get("title", p.stem)), scenarios
