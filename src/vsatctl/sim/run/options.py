"""Build a :class:`Scenario` from flat options (the CLI's, or a scenario file's keys).

The keys are the ``vsatctl simulate`` option names with dashes as underscores, e.g.
``{"from": 1000, "to": 4000, "controller": "pi", "kp": 2.4, "trajectory": "trapezoid"}``:
the loop's (:data:`vsatctl.loop.LOOP_OPTIONS`, resolved over a base loop by
:func:`vsatctl.loop.resolve_loop`), the plant's integration step, and the move's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...errors import ConfigError
from ...fileio import read_toml_file
from ...kinematics import ElevationLinkage
from ...loop import (
    LOOP_BASES,
    LOOP_KEYS,
    LOOP_OPTIONS,
    LoopOption,
    check_option_types,
    options_of,
    resolve_loop,
)
from ...plant.disturbances import Disturbances
from .scenario import Scenario

#: The options of a run that `simulate` and `montecarlo` share: the loop's and the plant's
#: integration step.
RUN_OPTIONS = (
    *LOOP_OPTIONS,
    *options_of(Scenario, {"plant_dt": ("plant_dt_s", "Plant integration step [s].")}),
)
RUN_KEYS = tuple(o.key for o in RUN_OPTIONS)
#: The options of one move (not shared with montecarlo, which samples them).
MOVE_OPTIONS: tuple[LoopOption, ...] = (
    *options_of(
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
    *options_of(
        Disturbances,
        {
            "load_kg": ("load_kg", "Added load mass [kg]."),
            "load_at": ("load_at", "reflector | feedhorn."),
            "wind": ("wind_m_s", "Wind speed [m/s], -60..60: > 0 onto the face, < 0 from behind."),
            "gust": ("gust_m_s", "Sinusoidal gust amplitude [m/s]."),
            "gust_period": ("gust_period_s", "Gust period [s]."),
            "gust_model": ("gust_model", "sine | kaimal (turbulence of sigma --gust)."),
            "gust_seed": ("gust_seed", "The Kaimal gusts' seed."),
        },
    ),
)
_KIND = {o.key: o.kind for o in (*RUN_OPTIONS, *MOVE_OPTIONS)}
# a name for a spec (trajectory, shaper), a switch of all effects, the base loop
_KIND |= {"trajectory": "str", "shaper": "str", "ideal": "bool", "loop": "str"}
OPTION_KEYS = set(_KIND)


def option_kind(key: str) -> str:
    """bool, str, list (of numbers) or number: the type an option's value must have."""
    return _KIND[key]


def scenario_from_options(
    opts: dict[str, Any], linkage: ElevationLinkage, *, base: str = "profile"
) -> Scenario:
    """Validate flat options and build the scenario: the loop resolved from ``base`` (or the
    options' own ``loop`` key) with the loop options over it, then the move (targets through
    the inverse kinematics)."""
    unknown = set(opts) - OPTION_KEYS
    if unknown:
        raise ConfigError(
            f"unknown simulate option(s): {', '.join(sorted(unknown))}; "
            f"valid: {', '.join(sorted(OPTION_KEYS))}"
        )
    o = {k: v for k, v in opts.items() if v is not None}
    check_option_types(o, _KIND)
    base = o.pop("loop", base)
    if base not in LOOP_BASES:
        raise ConfigError(f"loop must be one of {', '.join(LOOP_BASES)}; got {base!r}")
    loop = resolve_loop(linkage.profile, base, {k: o[k] for k in (*LOOP_KEYS, "ideal") if k in o})
    common = dict(
        disturbances=Disturbances(
            load_kg=o.get("load_kg", 0.0),
            load_at=o.get("load_at", "reflector"),
            wind_m_s=o.get("wind", 0.0),
            gust_m_s=o.get("gust", 0.0),
            gust_period_s=o.get("gust_period", 4.0),
            gust_model=o.get("gust_model", "sine"),
            gust_seed=o.get("gust_seed", 0),
        ),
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
        s0 = float(linkage.bits_from_elevation(o["from_deg"]))
        s1 = float(linkage.bits_from_elevation(o["to_deg"]))
    else:
        s0, s1 = float(o.get("from", 1000.0)), float(o.get("to", 4000.0))
    sc = Scenario.from_loop(loop, start_bits=s0, target_bits=s1, **common)
    sc.check_range(linkage)
    return sc


def load_scenario_file(
    path: str | Path,
    linkage: ElevationLinkage,
    overrides: dict[str, Any] | None = None,
    *,
    base: str = "profile",
) -> tuple[str, list[Scenario]]:
    """Read a scenario file: ``title``, a ``[defaults]`` table and ``[[run]]`` tables of
    simulate options.  ``overrides`` (e.g. from the command line) apply under each run; each
    run's loop is resolved from ``base`` unless the file's ``loop`` key names another."""
    p = Path(path)
    data = read_toml_file(p, "scenario file", "title, [defaults], [[run]]")
    runs, defaults = data.get("run", []), data.get("defaults", {})
    if not runs:
        raise ConfigError(f"scenario file {p}: no [[run]] tables")
    merged = {**(overrides or {}), **defaults}
    scenarios = []
    for i, run in enumerate(runs, 1):
        try:
            sc = scenario_from_options({**merged, **run}, linkage, base=base)
        except ConfigError as err:
            raise ConfigError(f"scenario file {p}, run {i}: {err}") from None
        if not sc.label:
            sc = sc.replace(label=f"run {i}: {sc.loop_label()}")
        scenarios.append(sc)
    return str(data.get("title", p.stem)), scenarios
