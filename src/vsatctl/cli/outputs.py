"""Every command's outputs checked against its inputs before the command starts its work.

The option callbacks (:func:`vsatctl.cli.common.out_file_callback`, ``--plot``, ``--mat``)
already refuse an output that is a folder, a FIFO or a device, or that cannot be written.  What
a single option cannot see is the rest of the command line: an output that is the same file as
one of the inputs (``simulate --csv`` onto the ``--profile``, ``--plot`` through a symlink onto
the CSV log it reads, ``kinematics table --out`` onto the profile), two outputs naming one file,
or a ``--write-profile`` file that already exists without ``--force``.  :func:`guard` wraps a
command (and its subcommands) so that check runs on the parsed parameters, once, centrally,
before the command's own code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..fileio import refuse_output_onto_inputs
from .run import Escape

#: parameter names that are outputs (a file, or a folder for --out of report/firmware and
#: --plot-dir/--out-dir); every other path parameter is an input
OUTPUT_PARAMS = frozenset(
    {"csv", "mat", "plot", "write_profile", "log", "out", "plot_dir", "out_dir", "path"}
)


def _paths(value: Any) -> list[Path]:
    if isinstance(value, Path):
        return [value]
    if isinstance(value, list | tuple):
        return [v for v in value if isinstance(v, Path)]
    return []


def _label(param) -> str:
    opts = [o for o in getattr(param, "opts", []) if o.startswith("--")]
    if opts:
        return "/".join(opts)
    return str(getattr(param, "human_readable_name", None) or param.name).upper()


def _context_params(ctx) -> list[tuple[str, str, Any]]:
    """(name, label, value) of the command's parameters and of its parents' (a group's
    ``--profile`` applies to its subcommand)."""
    out = []
    while ctx is not None:
        labels = {p.name: _label(p) for p in ctx.command.params}
        out += [(k, labels.get(k, k), v) for k, v in (ctx.params or {}).items()]
        ctx = ctx.parent
    return out


def check_context(ctx) -> None:
    """Refuse, before any work, an output onto an input, two outputs onto one file, or an
    existing --write-profile file without --force."""
    outputs: dict[str, Path] = {}
    inputs: dict[str, Path] = {}
    own = {k for k in (ctx.params or {})}
    for name, label, value in _context_params(ctx):
        for i, p in enumerate(_paths(value)):
            key = label if i == 0 else f"{label} ({i + 1})"
            if name in OUTPUT_PARAMS:
                if name in own and str(p) != "-" and not p.is_dir():
                    outputs.setdefault(key, p)
            else:
                inputs.setdefault(key, p)
    refuse_output_onto_inputs(outputs, inputs)
    params = ctx.params or {}
    wp = params.get("write_profile")
    if isinstance(wp, Path) and "force" in params and not params["force"] and wp.exists():
        raise ConfigError(f"--write-profile {wp} exists; pass --force to overwrite it")


def guard(cmd) -> Any:
    """Wrap ``cmd.invoke`` (and every subcommand's) with :func:`check_context`, and turn an
    interrupt or a closed stdout pipe into :class:`~vsatctl.cli.run.Escape` (typer would
    swallow them)."""
    if getattr(cmd, "_vsatctl_guarded", False):
        return cmd
    invoke = cmd.invoke

    def guarded(ctx):
        try:
            check_context(ctx)
            return invoke(ctx)
        except KeyboardInterrupt as err:  # Ctrl-C, SIGTERM, SIGHUP (cli.run.Interrupted)
            raise Escape.from_interrupt(err) from None
        except BrokenPipeError:  # the reader of stdout went away (| head -1)
            raise Escape.closed_pipe() from None

    cmd.invoke = guarded
    cmd._vsatctl_guarded = True
    for sub in (getattr(cmd, "commands", None) or {}).values():
        guard(sub)
    return cmd
