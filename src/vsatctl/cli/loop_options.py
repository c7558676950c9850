"""Options shared by the commands that configure one closed loop (`simulate`, `montecarlo`).

The options are :data:`vsatctl.sim.run.options.RUN_OPTIONS` (each a field of a dataclass);
:func:`with_loop_options` puts them, once, into a command's signature in place of its
``loop`` parameter and hands the given ones to the command as the ``loop`` dict (keys of
:func:`vsatctl.sim.run.options.scenario_from_options`).
"""

from __future__ import annotations

from typing import Annotated, Any

import typer

from ..loop import LoopOption
from ..sim.run.options import RUN_OPTIONS, option_kind
from .common import option_group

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


#: Replace a command's ``loop`` parameter by the loop options (typer reads the new signature);
#: the command receives the given ones (not None) as ``loop``.
with_loop_options = option_group(
    "loop",
    [(o.key, _annotation(o), None) for o in RUN_OPTIONS],
    pack=lambda **given: {k: v for k, v in given.items() if v is not None},
)


def given_options(
    params: dict[str, Any], keys, rename: dict[str, str] | None = None
) -> dict[str, Any]:
    """The options among ``keys`` (and ``rename``'s) the user gave, from
    ``typer.Context.params``, under their scenario keys."""
    rename = rename or {}
    keys = set(keys) | set(rename)
    return {rename.get(k, k): v for k, v in params.items() if k in keys and v is not None}
