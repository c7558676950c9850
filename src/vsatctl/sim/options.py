"""Build a :class:`Scenario` from flat options (the CLI's, or a scenario file's keys).

The keys are the ``vsatctl simulate`` option names with dashes as underscores, e.g.
``{"from": 1000, "to": 4000, "controller": "pi", "kp": 2.4, "trajectory": "trapezoid"}``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..control.pid import ControllerSpec
from ..control.shaper import ShaperSpec
from ..control.trajectory import TrajectorySpec
from ..errors import ConfigError
from ..fileio import read_toml
from ..kinematics import ElevationLinkage
from ..plant.disturbances import Disturbances
from ..plant.effects import HardwareEffects
from .scenario import Scenario


@dataclass(frozen=True)
class LoopOption:
    """One option of the closed loop: its key (the CLI option with dashes as underscores, the
    scenario file's key), the dataclass field it sets, and its help text.  Its kind (bool,
    str, list of numbers, number) comes from the field's type."""

    key: str
    owner: type
    field: str
    help: str

    @property
    def kind(self) -> str:
        return _kind(typing.get_type_hints(self.owner)[self.field])

    @property
    def flag(self) -> str:
        return "--" + self.key.replace("_", "-")


def _kind(tp) -> str:
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _kind(args[0])
    if tp is bool:
        return "bool"
    if tp is str or origin is typing.Literal:
        return "str"
    if origin is tuple:
        return "list"
    return "number"


def _options(owner: type, rows: dict[str, tuple[str, str]]) -> tuple[LoopOption, ...]:
    names = {f.name for f in dataclasses.fields(owner)}
    for key, (fld, _) in rows.items():  # a renamed field fails at import, not at run time
        if fld not in names:
            raise AssertionError(f"{owner.__name__} has no field {fld!r} (option {key})")
    return tuple(LoopOption(k, owner, fld, h) for k, (fld, h) in rows.items())


#: The loop options `simulate` and `montecarlo` share, each the field of a dataclass.
LOOP_OPTIONS: tuple[LoopOption, ...] = (
    *_options(
        ControllerSpec,
        {
            "controller": ("kind", "p | lead | pi | pid | pi-notch | pid-lpf | notch."),
            "kp": ("kp", "Proportional gain."),
            "ki": ("ki", "Integral gain [1/s]."),
            "kd": ("kd", "Derivative gain [s]."),
            "acc_limit": ("acc_limit", "Accumulated-error limit [BITS]."),
            "lead": ("lead", "Lead K,Z,P (gain, zero and pole [rad/s])."),
            "notch": ("notch", "Notch WN,ZETA [rad/s, -]."),
            "notch_poles": ("notch_poles", "Notch poles N1[,N2] [rad/s]."),
            "lpf": ("lpf", "Derivative low-pass WC,ZETA [rad/s, -]."),
            "fixed_point": ("fixed_point", "Firmware x100 fixed point."),
            "feedforward": ("feedforward", "Trajectory feed-forward gain K (0 = off)."),
            "anti_windup": (
                "anti_windup",
                "none | clamp-sum (= --acc-limit) | conditional | back-calculation.",
            ),
            "kt": ("kt", "Back-calculation tracking gain [1/s] (Ki/Kp)."),
        },
    ),
    LoopOption("trajectory", Scenario, "trajectory", "none | trapezoid | scurve."),
    *_options(
        TrajectorySpec,
        {
            "vmax": ("vmax_bits_s", "Trajectory max velocity [BITS/s] (350)."),
            "accel": ("accel_bits_s2", "Trajectory acceleration [BITS/s^2] (350)."),
            "decel": ("decel_bits_s2", "Trajectory deceleration [BITS/s^2] (= accel)."),
            "stop_rule": ("stop_rule", "exact | thesis (midpoint rule)."),
            "jerk": ("jerk_bits_s3", "S-curve jerk [BITS/s^3] (10 x accel)."),
            "vmax_down": ("vmax_down_bits_s", "S-curve max velocity moving down [BITS/s]."),
            "governor_bits": (
                "governor_bits",
                "S-curve following-error governor: lead of the reference [BITS] beyond which "
                "the plan slows (off).",
            ),
            "governor_decel": (
                "governor_decel_bits_s2",
                "How fast the governor slows the plan [BITS/s^2] (200).",
            ),
        },
    ),
    LoopOption(
        "shaper", Scenario, "shaper", "Input shaper: none | zv | zvd | mzv | ei | 2hump-ei."
    ),
    *_options(
        ShaperSpec,
        {
            "shaper_freq": ("freq_hz", "Shaper mode frequency [Hz] (profile's feedhorn)."),
            "shaper_zeta": ("zeta", "Shaper mode damping ratio (profile's feedhorn)."),
        },
    ),
    *_options(
        Scenario,
        {
            "plant": ("plant", "actuator | linearized | nonlinear | flexible."),
            "plant_dt": ("plant_dt_s", "Plant integration step [s]."),
        },
    ),
    *_options(
        HardwareEffects,
        {
            "correction": ("correction", "Feed-forward correction gain [-]."),
            "gravity": ("gravity", "off | constant | linkage."),
            "stall_stop": ("stall_stop_s", "Firmware stall stop after S [s]."),
            "saturation": ("saturation", "Clip the input to +/- u_max."),
            "current_limit": ("current_limit", "Clip the motor current."),
            "deadzone": ("deadzone", "Dead-zone stiction."),
            "friction": ("friction", "Coulomb + viscous friction."),
            "integer_pwm": ("integer_pwm", "Integer PWM counts."),
            "integer_bits": ("integer_bits", "Integer potentiometer counts."),
            "delay": ("delay", "One-period computational delay."),
        },
    ),
)
LOOP_KEYS = tuple(o.key for o in LOOP_OPTIONS)
#: the switchable hardware effects (boolean fields of HardwareEffects that can be turned off)
EFFECT_SWITCHES = tuple(
    o.key for o in LOOP_OPTIONS if o.owner is HardwareEffects and o.kind == "bool"
)
#: The options of one move (not shared with montecarlo, which samples them).
MOVE_OPTIONS: tuple[LoopOption, ...] = (
    *_options(
        Scenario,
        {
            "label": ("label", "Label of the run."),
            "from": ("start_bits", "Start position [BITS]."),
            "to": ("target_bits", "Target position [BITS]."),
            "duration": ("duration_s", "Simulated time [s] (default 15)."),
        },
    ),
    LoopOption("from_deg", Scenario, "start_bits", "Start elevation [deg]."),
    LoopOption("to_deg", Scenario, "target_bits", "Target elevation [deg]."),
    *_options(
        Disturbances,
        {
            "load_kg": ("load_kg", "Added load mass [kg]."),
            "load_at": ("load_at", "reflector | feedhorn."),
            "wind": ("wind_m_s", "Wind speed [m/s]."),
            "gust": ("gust_m_s", "Sinusoidal gust amplitude [m/s]."),
            "gust_period": ("gust_period_s", "Gust period [s]."),
        },
    ),
)
_KIND = {o.key: o.kind for o in (*LOOP_OPTIONS, *MOVE_OPTIONS)}
# a name for a spec (trajectory, shaper), a switch of all effects
_KIND |= {"trajectory": "str", "shaper": "str", "ideal": "bool"}
OPTION_KEYS = set(_KIND)


def option_kind(key: str) -> str:
    """bool, str, list (of numbers) or number: the type an option's value must have."""
    return _KIND[key]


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


def _check_types(o: dict[str, Any]) -> None:
    """Each option must have its type (a scenario file can hold anything TOML can)."""
    what = {
        "bool": "true or false",
        "str": "a string",
        "list": "comma-separated numbers or a list of numbers",
        "number": "a number",
    }
    for k, v in o.items():
        if v is None:
            continue
        kind = _KIND[k]
        if kind == "bool":
            ok = isinstance(v, bool)
        elif kind == "str":
            ok = isinstance(v, str)
        elif kind == "list":
            ok = isinstance(v, str) or (
                isinstance(v, list | tuple)
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
            )
        else:
            ok = isinstance(v, int | float) and not isinstance(v, bool)
        if not ok:
            raise ConfigError(f"{k} must be {what[kind]}, got {v!r}")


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
        feedforward=o.get("feedforward", 0.0),
        anti_windup=o.get("anti_windup"),
        kt=o.get("kt"),
    )
    kind = o.get("trajectory", "none")
    if kind not in ("none", "trapezoid", "scurve"):
        raise ConfigError(f"trajectory must be none, trapezoid or scurve, got {kind!r}")
    traj = None
    if kind != "none":
        traj = TrajectorySpec(
            vmax_bits_s=o.get("vmax", 350.0),
            accel_bits_s2=o.get("accel", 350.0),
            decel_bits_s2=o.get("decel"),
            stop_rule=o.get("stop_rule", "exact"),
            shape=kind,
            jerk_bits_s3=o.get("jerk"),
            vmax_down_bits_s=o.get("vmax_down"),
            governor_bits=o.get("governor_bits"),
            governor_decel_bits_s2=o.get("governor_decel"),
        )
    elif any(k in o for k in ("vmax", "accel", "decel", "jerk", "vmax_down", "governor_bits",
                              "governor_decel")):  # fmt: skip
        raise ConfigError(
            "--vmax/--accel/--decel/--jerk need --trajectory trapezoid or scurve"
        )
    shaper = None
    if o.get("shaper") == "none":  # off (the profile's shaper dropped)
        if "shaper_freq" in o or "shaper_zeta" in o:
            raise ConfigError("--shaper-freq/--shaper-zeta need --shaper zv|zvd|mzv|ei|2hump-ei")
    elif "shaper" in o:
        mode = {k: o[m] for k, m in (("freq_hz", "shaper_freq"), ("zeta", "shaper_zeta"))
                if m in o}  # fmt: skip
        shaper = ShaperSpec.from_profile(linkage.profile, o["shaper"], **mode)
    elif "shaper_freq" in o or "shaper_zeta" in o:
        raise ConfigError("--shaper-freq/--shaper-zeta need --shaper zv|zvd|mzv|ei|2hump-ei")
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
        shaper=shaper,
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
            sc = sc.replace(label=f"run {i}: {sc.loop_label()}")
        scenarios.append(sc)
    return str(data.get("title", p.stem)), scenarios
