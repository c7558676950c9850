"""Options shared by the commands that configure one closed loop (`simulate`, `montecarlo`).

The options are :data:`vsatctl.sim.run.options.RUN_OPTIONS` (each a field of a dataclass);
:func:`with_loop_options` puts them, once, into a command's signature in place of its
``loop`` parameter and hands the given ones to the command as the ``loop`` dict (keys of
:func:`vsatctl.sim.run.options.scenario_from_options`).
"""

from __future__ import annotations

import functools
import inspect
from typing import Annotated, Any

import typer

from ..loop import LoopOption
from ..sim.run.options import RUN_KEYS, RUN_OPTIONS, option_kind

Opt = typer.Option
BandPct = Annotated[float, Opt("--band-pct", help="Settling band [% of the move].")]
#: the base loop the other loop options override (vsatctl.loop.resolve_loop)
LoopBase = Annotated[
    str,
    Opt(
        "--loop",
        help="The base loop the other options override: profile (its [loop]), thesis (PI "
        "2.4/5 + trapezoid 350, the thesis's tuned loop) or bare (PI thesis gains, no "
        "trajectory, correction 1.0, gravity off).",
    ),
]

#: the placeholder of the loop options in a command's signature
LoopOptions = dict[str, Any] | None

_TYPES = {"bool": bool | None, "str": str | None, "list": str | None, "number": float | None}


def _annotation(o: LoopOption):
    decl, kind = o.flag, option_kind(o.key)
    if kind == "bool":
        decl += "/--float" if o.key == "fixed_point" else "/--no-" + o.flag[2:]
    return Annotated[_TYPES[kind], Opt(decl, help=o.help)]


def with_loop_options(func):
    """Replace ``func``'s ``loop`` parameter by the loop options (typer reads the new
    signature); ``func`` receives the given ones (not None) as ``loop``."""
    sig = inspect.signature(func, eval_str=True)
    params = []
    for p in sig.parameters.values():
        if p.name != "loop":
            params.append(p)
            continue
        params += [
            inspect.Parameter(o.key, inspect.Parameter.KEYWORD_ONLY, default=None,
                              annotation=_annotation(o))
            for o in RUN_OPTIONS
        ]  # fmt: skip
    params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in params]

    @functools.wraps(func)
    def command(*args, **kwargs):
        loop = {k: kwargs.pop(k) for k in RUN_KEYS if k in kwargs}
        return func(*args, loop={k: v for k, v in loop.items() if v is not None}, **kwargs)

    command.__signature__ = sig.replace(parameters=params)
    command.__annotations__ = {p.name: p.annotation for p in params} | {
        "return": sig.return_annotation
    }
    return command


def given_options(
    params: dict[str, Any], keys, rename: dict[str, str] | None = None
) -> dict[str, Any]:
    """The options among ``keys`` (and ``rename``'s) the user gave, from
    ``typer.Context.params``, under their scenario keys."""
    rename = rename or {}
    keys = set(keys) | set(rename)
    return {rename.get(k, k): v for k, v in params.items() if k in keys and v is not None}
