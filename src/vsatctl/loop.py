"""The one resolved loop (issue 28): what every command runs, built once from the profile.

A :class:`ResolvedLoop` is frozen: the controller, trajectory, input shaper, plant and hardware
effects as specs, the settling band of the metrics, the controller period and fixed-point
scale, and (derived, a pure function) the quantised integer coefficients the firmware computes
with.  ``simulate``, ``montecarlo``, ``point --simulate``, ``serve``, ``tune``, ``report``,
:class:`~vsatctl.sim.run.scenario.Scenario` and ``firmware generate/sil/pil`` all take one, so a
``[loop]`` key reaches the kernel, the daemon and the C by this one path.

:func:`resolve_loop` builds it from a **base** and the flat options a user gives on top:

* ``"profile"`` (the default): the profile's ``[loop]``;
* ``"thesis"``: the thesis's tuned loop (SPEC 10, thesis 4.3: PI 2.4/5, the 350/350
  trapezoid, no beyond-PI block; :data:`vsatctl.profile.THESIS_LOOP`) on the profile's plant
  and hardware effects;
* ``"bare"``: none of the profile's loop: the specs' own defaults (PI with the thesis's gains,
  no trajectory, no shaper, correction 1.0, gravity off) — :class:`Scenario`'s defaults.

Rules, so that an override means what it says:

* ``controller`` of another kind than the base's drops the base's gains (the kind's thesis
  gains apply, as ControllerSpec documents);
* ``trajectory = "none"`` drops the trajectory's speeds; another shape than the base's drops
  the shape-specific settings (the S-curve's jerk, down speed and governor);
* ``shaper = "none"`` drops the base's input shaper (and its mode);
* ``ideal`` turns every hardware effect off (the base's switches and gravity are not applied;
  its correction gain still is).

The option keys are the ``vsatctl simulate`` option names with dashes as underscores
(:data:`LOOP_OPTIONS`, each a field of one spec).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .control.coefficients import CtrlParams, ctrl_params
from .control.pid import ControllerSpec
from .control.shaper import ShaperSpec
from .control.trajectory import TrajectorySpec
from .errors import ConfigError, ProfileError
from .plant import PLANTS
from .plant.effects import HardwareEffects
from .profile import THESIS_LOOP, Loop, Profile

#: the bases a loop is resolved from (``--loop``)
LOOP_BASES = ("profile", "thesis", "bare")


def loop_label(
    controller: ControllerSpec, trajectory: TrajectorySpec | None, shaper: ShaperSpec | None
) -> str:
    """One line naming a loop: 'PI Kp=16 Ki=10 conditional FF=1, S-curve V 500 (540 down)
    BITS/s, ... + MZV shaper (2.55 Hz, zeta 0.05)' (controller, trajectory, shaper)."""
    traj = "no trajectory" if trajectory is None else trajectory.label()
    return f"{controller.label()}, {traj}" + ("" if shaper is None else f" + {shaper.label()}")


@dataclass(frozen=True)
class ResolvedLoop:
    """One closed loop, resolved: what the kernel, the daemon and the firmware run.

    Parameters
    ----------
    controller : ControllerSpec, optional
        The discrete controller (gains, filters, feed-forward, anti-windup).
    trajectory : TrajectorySpec, optional
        The reference generator; None (default): a step to the target.
    plant : {"actuator", "linearized", "nonlinear", "flexible"}, optional
        The plant model (default "actuator").
    effects : HardwareEffects, optional
        The hardware effects (saturation, friction, gravity, correction gain, ...).
    shaper : ShaperSpec, optional
        The input shaper on the reference, its mode resolved (the profile's feedhorn unless
        set); None (default): none.
    band_deg : float, optional
        The absolute settling band of the metrics [deg], within 0..10 (default 0.1).
    period_s : float, optional
        The controller period T [s] (the profile's ``[controller] period_s``; default 0.01).
    scale : int, optional
        The firmware's fixed-point scale (``[controller] fixed_point_scale``; default 100).
    base : str, optional
        Where it came from ("profile SF1200", "thesis", "bare", "design", ...), for labels;
        not part of its equality.
    """

    controller: ControllerSpec = field(default_factory=ControllerSpec)
    trajectory: TrajectorySpec | None = None
    plant: str = "actuator"
    effects: HardwareEffects = field(default_factory=HardwareEffects)
    shaper: ShaperSpec | None = None
    band_deg: float = 0.1
    period_s: float = 0.01
    scale: int = 100
    base: str = field(default="bare", compare=False)

    def __post_init__(self):
        if self.plant not in PLANTS:
            raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {self.plant!r}")
        b = self.band_deg
        if not (isinstance(b, int | float) and math.isfinite(b) and 0 < b <= 10):
            raise ConfigError(f"band_deg must be within 0..10 deg (exclusive of 0), got {b!r}")

    def label(self) -> str:
        """The loop in one line (:func:`loop_label`).

        Returns
        -------
        str
            e.g. 'PI Kp=2.4 Ki=5, trapezoid V 350 BITS/s, A 350 BITS/s^2'.
        """
        return loop_label(self.controller, self.trajectory, self.shaper)

    @functools.cached_property
    def coefficients(self) -> CtrlParams:
        """The controller's quantised integer coefficients at ``period_s`` and ``scale`` (the
        firmware's ``vsat_ctrl_params_t``, :func:`vsatctl.control.coefficients.ctrl_params`: a
        pure function of the specs); a ConfigError when the gains do not fit the firmware's
        64-bit fixed point."""
        rate = round(1.0 / self.period_s)
        spec = dataclasses.replace(self.controller, fixed_point=True)
        return ctrl_params(spec, self.period_s, self.scale, rate * rate)

    def replace(self, **changes) -> ResolvedLoop:
        """A copy with some fields changed (``loop.replace(plant="flexible")``).

        Parameters
        ----------
        **changes
            Fields of :class:`ResolvedLoop` and their new values.

        Returns
        -------
        ResolvedLoop
        """
        return dataclasses.replace(self, **changes)

    def scenario_fields(self) -> dict[str, Any]:
        """The loop's fields of a :class:`~vsatctl.sim.run.scenario.Scenario`
        (``Scenario.from_loop``).

        Returns
        -------
        dict
            ``controller``, ``trajectory``, ``plant``, ``effects`` and ``shaper``.
        """
        return {"controller": self.controller, "trajectory": self.trajectory,
                "plant": self.plant, "effects": self.effects, "shaper": self.shaper}  # fmt: skip

    def to_dict(self) -> dict:
        """Every setting, JSON-ready.

        Returns
        -------
        dict
            ``controller``, ``trajectory``, ``plant``, ``effects``, ``shaper`` with the field
            names of ControllerSpec, TrajectorySpec, HardwareEffects and ShaperSpec
            (``trajectory``/``shaper`` None: none).
        """
        return {
            "controller": self.controller.to_dict(),
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(),
            "plant": self.plant,
            "effects": self.effects.to_dict(),
            "shaper": None if self.shaper is None else self.shaper.to_dict(),
        }

    def has_beyond_pi(self) -> bool:
        """Whether the loop uses a block beyond the thesis's (issue 14).

        Returns
        -------
        bool
            True with trajectory feed-forward, an anti-windup that limits the integral's
            contribution, the S-curve or an input shaper.
        """
        c, tr = self.controller, self.trajectory
        return bool(
            c.feedforward
            or c.anti_windup in ("conditional", "back-calculation")
            or (tr is not None and tr.shape == "scurve")
            or self.shaper is not None
        )

    def __repr__(self) -> str:
        return f"<ResolvedLoop {self.label()}; {self.plant} plant; from {self.base}>"


# --- the options ---------------------------------------------------------------------------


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


def options_of(owner: type, rows: dict[str, tuple[str, str]]) -> tuple[LoopOption, ...]:
    """LoopOptions for ``owner``'s fields: ``{key: (field, help)}`` (a renamed field fails at
    import, not at run time)."""
    names = {f.name for f in dataclasses.fields(owner)}
    for key, (fld, _) in rows.items():
        if fld not in names:
            raise AssertionError(f"{owner.__name__} has no field {fld!r} (option {key})")
    return tuple(LoopOption(k, owner, fld, h) for k, (fld, h) in rows.items())


#: The loop options (`simulate`, `montecarlo`, scenario files), each the field of a spec.
LOOP_OPTIONS: tuple[LoopOption, ...] = (
    *options_of(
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
            "method": (
                "method",
                "Discretisation of the lead: backward_euler | forward_euler | tustin | zoh | foh.",
            ),
        },
    ),
    LoopOption("trajectory", ResolvedLoop, "trajectory", "none | trapezoid | scurve."),
    *options_of(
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
            "speed_margin": ("speed_margin", "S-curve: plan this fraction below the top speed."),
        },
    ),
    LoopOption(
        "shaper", ResolvedLoop, "shaper", "Input shaper: none | zv | zvd | mzv | ei | 2hump-ei."
    ),
    *options_of(
        ShaperSpec,
        {
            "shaper_freq": ("freq_hz", "Shaper mode frequency [Hz] (profile's feedhorn)."),
            "shaper_zeta": ("zeta", "Shaper mode damping ratio (profile's feedhorn)."),
        },
    ),
    LoopOption("plant", ResolvedLoop, "plant", "actuator | linearized | nonlinear | flexible."),
    *options_of(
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
            "noise": ("noise", "Potentiometer noise ([sensor] noise_counts_sigma)."),
        },
    ),
)
LOOP_KEYS = tuple(o.key for o in LOOP_OPTIONS)
#: the switchable hardware effects (boolean fields of HardwareEffects that can be turned off)
EFFECT_SWITCHES = tuple(
    o.key for o in LOOP_OPTIONS if o.owner is HardwareEffects and o.kind == "bool"
)
#: the S-curve's own trajectory options (dropped when the user picks another shape)
_SHAPE_KEYS = frozenset({"jerk", "vmax_down", "governor_bits", "governor_decel", "speed_margin"})
_TRAJ_KEYS = ("vmax", "accel", "decel", "jerk", "vmax_down", "governor_bits", "governor_decel",
              "speed_margin")  # fmt: skip


def _section_names() -> dict[str, tuple[str, type]]:
    """``[loop]`` field name -> (option key, owner): every option whose spec field a
    ``[loop]`` field names (the controller's kind is ``controller``, the shaper's mode
    ``shaper_freq_hz``/``shaper_zeta``)."""
    out = {}
    for o in LOOP_OPTIONS:
        name = {"kind": "controller"}.get(o.field, o.field)
        if o.owner is ShaperSpec:
            name = f"shaper_{name}"
        out.setdefault(name, (o.key, o.owner))
    return out


def section_options(section: Loop, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A ``[loop]`` section as flat loop options, less what ``given`` drops (the module's
    rules)."""
    given = given or {}
    same_kind = given.get("controller", section.controller) == section.controller
    keep_traj = section.trajectory != "none" and given.get("trajectory") != "none"
    same_shape = given.get("trajectory", section.trajectory) == section.trajectory
    keep_shaper = given.get("shaper", section.shaper) not in (None, "none")
    out: dict[str, Any] = {}
    for name, (key, owner) in _section_names().items():
        if name not in type(section).model_fields:
            continue
        v = getattr(section, name)
        always = key in ("controller", "trajectory", "plant", "correction")
        dropped = (
            (owner is ControllerSpec and not same_kind)
            or (owner is TrajectorySpec and not keep_traj)
            or (owner is TrajectorySpec and not same_shape and key in _SHAPE_KEYS)
            or (owner is ShaperSpec and not keep_shaper)
            or (owner is HardwareEffects and bool(given.get("ideal")))
        )
        if v is None or (dropped and not always):
            continue
        if key == "fixed_point" and not v:
            continue
        out[key] = list(v) if isinstance(v, tuple) else v
    return out


def base_section(profile: Profile, base: str) -> Loop | None:
    """The ``[loop]`` section a base stands for (None for "bare")."""
    if base not in LOOP_BASES:
        raise ConfigError(f"loop must be one of {', '.join(LOOP_BASES)}; got {base!r}")
    if base == "bare":
        return None
    if base == "thesis":
        return Loop(**{**profile.loop.model_dump(), **THESIS_LOOP})
    return profile.loop


def resolve_loop(
    profile: Profile, base: str = "profile", options: Mapping[str, Any] | None = None
) -> ResolvedLoop:
    """The one resolved loop of ``profile``: ``base`` with ``options`` over it.

    Parameters
    ----------
    profile : Profile
        The antenna: its ``[loop]``, its feedhorn (the shaper's default mode), its controller
        period and fixed-point scale.
    base : {"profile", "thesis", "bare"}, optional
        What the options override (the module's docstring; default "profile").
    options : mapping, optional
        Flat loop options (:data:`LOOP_KEYS`, the ``vsatctl simulate`` option names with
        dashes as underscores, and ``ideal``); None values are ignored.

    Returns
    -------
    ResolvedLoop

    Raises
    ------
    ProfileError
        The profile's own ``[loop]`` does not make a loop (named by its key).
    ConfigError
        An option is unknown, of the wrong type, or does not go with the others.
    """
    given = {k: v for k, v in (options or {}).items() if v is not None}
    unknown = set(given) - set(LOOP_KEYS) - {"ideal"}
    if unknown:
        raise ConfigError(
            f"unknown loop option(s): {', '.join(sorted(unknown))}; "
            f"valid: {', '.join(sorted(LOOP_KEYS))}"
        )
    check_option_types(given)
    section = base_section(profile, base)
    flat = {} if section is None else section_options(section, given)
    name = f"profile {profile.name}" if base == "profile" else base
    if section is not None and not given:
        try:
            return loop_from_options(flat, profile, base=name, band_deg=section.band_deg)
        except ConfigError as err:
            raise ProfileError(f"profile {profile.name} [loop]: {err}") from None
    band = profile.loop.band_deg if section is None else section.band_deg
    return loop_from_options({**flat, **given}, profile, base=name, band_deg=band)


_WHAT = {"bool": "true or false", "str": "a string",
         "list": "comma-separated numbers or a list of numbers", "number": "a number"}  # fmt: skip
# a name for a spec (trajectory, shaper), a switch of all effects
_OPTION_KIND = {o.key: o.kind for o in LOOP_OPTIONS} | {"trajectory": "str", "shaper": "str",
                                                        "ideal": "bool"}  # fmt: skip


def check_option_types(options: Mapping[str, Any], kinds: Mapping[str, str] | None = None):
    """Each option must have its type (a scenario file can hold anything TOML can)."""
    kinds = _OPTION_KIND if kinds is None else kinds
    for k, v in options.items():
        if v is None or k not in kinds:
            continue
        kind = kinds[k]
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
            raise ConfigError(f"{k} must be {_WHAT[kind]}, got {v!r}")


def option_kind(key: str) -> str:
    """bool, str, list (of numbers) or number: the type a loop option's value must have."""
    return _OPTION_KIND[key]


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


def _controller(o: Mapping[str, Any]) -> ControllerSpec:
    poles = _tuple("notch_poles", o.get("notch_poles"), (1, 2))
    if poles is not None and len(poles) == 1:
        poles = (poles[0], poles[0])
    return ControllerSpec(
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
        method=o.get("method", "backward_euler"),
    )


def _trajectory(o: Mapping[str, Any]) -> TrajectorySpec | None:
    kind = o.get("trajectory", "none")
    if kind not in ("none", "trapezoid", "scurve"):
        raise ConfigError(f"trajectory must be none, trapezoid or scurve, got {kind!r}")
    if kind == "none":
        if any(k in o for k in _TRAJ_KEYS):
            raise ConfigError(
                "--vmax/--accel/--decel/--jerk need --trajectory trapezoid or scurve"
            )
        return None
    return TrajectorySpec(
        vmax_bits_s=o.get("vmax", 350.0),
        accel_bits_s2=o.get("accel", 350.0),
        decel_bits_s2=o.get("decel"),
        stop_rule=o.get("stop_rule", "exact"),
        shape=kind,
        jerk_bits_s3=o.get("jerk"),
        vmax_down_bits_s=o.get("vmax_down"),
        governor_bits=o.get("governor_bits"),
        governor_decel_bits_s2=o.get("governor_decel"),
        speed_margin=o.get("speed_margin"),
    )


def _shaper(o: Mapping[str, Any], profile: Profile) -> ShaperSpec | None:
    mode = {k: o[m] for k, m in (("freq_hz", "shaper_freq"), ("zeta", "shaper_zeta")) if m in o}
    if o.get("shaper", "none") == "none":
        if mode:
            raise ConfigError("--shaper-freq/--shaper-zeta need --shaper zv|zvd|mzv|ei|2hump-ei")
        return None
    return ShaperSpec.from_profile(profile, o["shaper"], **mode)


def _effects(o: Mapping[str, Any]) -> HardwareEffects:
    if o.get("ideal"):
        clash = [k for k in (*EFFECT_SWITCHES, "stall_stop") if o.get(k)]
        if clash or o.get("gravity", "off") != "off":
            raise ConfigError(
                f"--ideal turns every effect off; it does not go with "
                f"{', '.join('--' + c.replace('_', '-') for c in clash) or '--gravity'}"
            )
        return HardwareEffects.ideal().replace(correction=o.get("correction", 1.0))
    return HardwareEffects(
        **{k: bool(o[k]) for k in EFFECT_SWITCHES if k in o},
        gravity=o.get("gravity", "off"),
        correction=o.get("correction", 1.0),
        stall_stop_s=o.get("stall_stop"),
    )


def loop_from_options(
    options: Mapping[str, Any], profile: Profile, *, base: str = "options", band_deg=None
) -> ResolvedLoop:
    """The loop that flat options describe exactly (nothing from the profile's ``[loop]``:
    unset options take the specs' defaults); the profile gives the shaper's default mode,
    the controller period and the fixed-point scale."""
    o = {k: v for k, v in options.items() if v is not None}
    check_option_types(o)
    return ResolvedLoop(
        controller=_controller(o),
        trajectory=_trajectory(o),
        plant=o.get("plant", "actuator"),
        effects=_effects(o),
        shaper=_shaper(o, profile),
        band_deg=profile.loop.band_deg if band_deg is None else band_deg,
        period_s=profile.controller.period_s,
        scale=profile.controller.fixed_point_scale,
        base=base,
    )


def loop_from_section(section: Loop, profile: Profile, *, base: str = "[loop]") -> ResolvedLoop:
    """The loop a ``[loop]`` table describes (e.g. one ``tune`` wrote), on ``profile``."""
    return loop_from_options(section_options(section), profile, base=base,
                             band_deg=section.band_deg)  # fmt: skip


__all__ = [
    "EFFECT_SWITCHES",
    "LOOP_BASES",
    "LOOP_KEYS",
    "LOOP_OPTIONS",
    "LoopOption",
    "ResolvedLoop",
    "check_option_types",
    "loop_from_options",
    "loop_from_section",
    "loop_label",
    "option_kind",
    "options_of",
    "resolve_loop",
    "section_options",
]
