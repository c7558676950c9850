"""The ``vsatctl`` command line: parse, call the library, render.  No maths lives here."""

from __future__ import annotations

import importlib
import sys
from typing import Annotated

import typer
from typer.core import TyperGroup

from ..errors import VsatctlError

#: command -> (module, attribute, "group" | "command"), in the order ``--help`` lists them.
#: Modules are imported when their command runs, so a command pays only for what it uses.
COMMANDS: dict[str, tuple[str, str, str]] = {
    "report": ("report_cmd", "report", "command"),
    "profile": ("profile_cmd", "app", "group"),
    "kinematics": ("kinematics_cmd", "app", "group"),
    "point": ("point_cmd", "point", "command"),
    "simulate": ("simulate_cmd", "simulate", "command"),
    "analyze": ("analyze_cmd", "analyze", "command"),
    "filter": ("filter_cmd", "app", "group"),
    "identify": ("identify_cmd", "app", "group"),
    "montecarlo": ("montecarlo_cmd", "montecarlo", "command"),
    "bench": ("bench_cmd", "bench", "command"),
    "serve": ("serve_cmd", "serve", "command"),
}


class LazyGroup(TyperGroup):
    """The root group: subcommands are built from their modules on first use."""

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: typer.Context, name: str):
        if name not in COMMANDS:
            return None
        module, attr, kind = COMMANDS[name]
        obj = getattr(importlib.import_module(f"{__package__}.{module}"), attr)
        if kind == "group":
            cmd = typer.main.get_command(obj)
        else:
            single = typer.Typer(add_completion=False, rich_markup_mode=None)
            single.command(name)(obj)
            cmd = typer.main.get_command(single)
        cmd.name = name
        return cmd


app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    name="vsatctl",
    cls=LazyGroup,
    help="Elevation-axis toolkit for VSAT antennas (built-in profile: SF1200).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"vsatctl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Elevation-axis toolkit for VSAT antennas (built-in profile: SF1200)."""


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; a VsatctlError becomes one line on stderr and exit 2."""
    try:
        app(args=argv, prog_name="vsatctl", standalone_mode=True)
    except SystemExit as exc:
        return _exit_code(exc.code)
    except VsatctlError as err:
        print(f"vsatctl: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # an output that failed after its checks (disk full, removed folder)
        from ..fileio import describe_os_error

        print(f"vsatctl: error: {describe_os_error(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vsatctl: interrupted", file=sys.stderr)
        return 130
    return 0


def _exit_code(code) -> int:
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
