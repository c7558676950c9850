"""The ``vsatctl`` command line: parse, call the library, render.  No maths lives here."""

from __future__ import annotations

import importlib
import sys
from typing import Annotated

import typer
from typer.core import TyperCommand, TyperGroup

from ..errors import VsatctlError

#: command -> (module, attribute, "group" | "command", one-line help), in the order ``--help``
#: lists them.  Modules are imported when their command runs, so a command pays only for what
#: it uses and ``vsatctl --help`` imports none of them (a test keeps the help lines equal to the
#: commands' own).
COMMANDS: dict[str, tuple[str, str, str, str]] = {
    "report": (
        "report_cmd",
        "report",
        "command",
        "Write DIR/index.html (figures in DIR/fig) and DIR/report.json: the whole design study.",
    ),
    "profile": (
        "profile_cmd",
        "app",
        "group",
        "Show or export the antenna profile.",
    ),
    "kinematics": (
        "kinematics_cmd",
        "app",
        "group",
        "Stroke <-> BITS <-> elevation: one pose, or the full-range table and figures.",
    ),
    "point": (
        "point_cmd",
        "point",
        "command",
        "Point at a geostationary satellite: azimuth, elevation, skew, stroke and BITS.",
    ),
    "simulate": (
        "simulate_cmd",
        "simulate",
        "command",
        "Simulate a closed-loop elevation move with the real hardware effects.",
    ),
    "analyze": (
        "analyze_cmd",
        "analyze",
        "command",
        "Root locus, eigenvalues, step characteristics, margins, Pade delay and z-plane "
        "poles of one loop -- or, with --thesis-tables, every thesis table recomputed.",
    ),
    "filter": (
        "filter_cmd",
        "app",
        "group",
        "Notch and 2nd-order low-pass filters: continuous G(s) and the backward-Euler "
        "difference equation (b, a with a[0] = 1).",
    ),
    "identify": (
        "identify_cmd",
        "app",
        "group",
        "Identify model parameters from logged CSV data (open-loop step, feedhorn mode, "
        "dead zone, noise spectrum).",
    ),
    "montecarlo": (
        "montecarlo_cmd",
        "montecarlo",
        "command",
        "Monte-Carlo robustness: simulate N sampled scenarios, report distributions, "
        "failures against the specs and the worst cases.",
    ),
    "tune": (
        "tune_cmd",
        "tune",
        "command",
        "Tune the loop against the physical pointing specs and verify the winner.",
    ),
    "bench": (
        "bench_cmd",
        "bench",
        "command",
        "Benchmark the simulator: one move against python-control, batch throughput, memory.",
    ),
    "serve": (
        "serve_cmd",
        "serve",
        "command",
        "Run the antenna as a Hamlib rotctld positioner (rotctl -m 2, Gpredict) in real time.",
    ),
    "shaper": (
        "shaper_cmd",
        "shaper",
        "command",
        "Each input shaper's added duration and residual vibration at 0 and +/-20 % error.",
    ),
    "record": (
        "record_cmd",
        "record",
        "command",
        "Record the firmware's telemetry (XT1) as the CSV `vsatctl identify` reads.",
    ),
    "experiment": (
        "experiment_cmd",
        "app",
        "group",
        "Identification experiments on the controller through its serial port.",
    ),
    "firmware": (
        "firmware_cmd",
        "app",
        "group",
        "The ATmega64 controller in C: generate, build, prove it bit-exact (SIL, PIL).",
    ),
}


class LazyGroup(TyperGroup):
    """The root group: subcommands are built from their modules on first use."""

    def invoke(self, ctx: typer.Context):
        """A signal or a closed pipe while a command's module is imported (seconds for the
        report's) ends as inside the command (:mod:`vsatctl.cli.run`)."""
        from .run import Escape

        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as err:
            raise Escape.from_interrupt(err) from None
        except BrokenPipeError:
            raise Escape.closed_pipe() from None

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: typer.Context, name: str):
        if name not in COMMANDS:
            return None
        module, attr, kind, _help = COMMANDS[name]
        obj = getattr(importlib.import_module(f"{__package__}.{module}"), attr)
        if kind == "group":
            cmd = typer.main.get_command(obj)
        else:
            single = typer.Typer(add_completion=False, rich_markup_mode=None)
            single.command(name)(obj)
            cmd = typer.main.get_command(single)
        cmd.name = name
        from .outputs import guard

        return guard(cmd)

    def format_commands(self, ctx: typer.Context, formatter) -> None:
        """List the commands from the table above, without importing their modules."""
        limit = formatter.width - 6 - max(len(n) for n in COMMANDS)
        rows = [(n, _short_help(n, limit)) for n in COMMANDS]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


def _short_help(name: str, limit: int) -> str:
    """The table's help line shortened to ``limit`` as the command's own ``--help`` lists it.

    A bare command object does the shortening (its public ``get_short_help_str``), so no
    private helper of typer or click is imported."""
    return TyperCommand(name, help=COMMANDS[name][3]).get_short_help_str(limit)


app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    name="vsatctl",
    cls=LazyGroup,
    help="Elevation-axis toolkit for VSAT antennas (built-in profile: SF1200).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=True,  # --install-completion / --show-completion [SHELL]
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    """``vsatctl --version`` / ``-V``: the installed distribution's version, then exit 0."""
    if value:
        typer.echo(f"vsatctl {_installed_version()}")
        raise typer.Exit()


def _installed_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vsatctl")
    except PackageNotFoundError:  # a source tree on PYTHONPATH, not installed
        from .. import __version__

        return __version__


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", "-V", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Elevation-axis toolkit for VSAT antennas (built-in profile: SF1200)."""


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; a VsatctlError becomes one line on stderr and exit 2.

    Also handled here, once for every command (:mod:`vsatctl.cli.run`): SIGINT, SIGTERM and
    SIGHUP end the command with one line and exit 130/143/129 (an output being written is
    left as it was); a closed pipe on stdout (``| head -1``) ends it quietly with exit 0; a
    closed stdout (``>&-``) is refused; stdout and stderr never fail on a character their
    encoding lacks; figures are always drawn with matplotlib's Agg backend.
    """
    from . import run

    code = run.prepare()
    if code is not None:
        return code
    try:
        with run.signals():
            code = _main(argv)
            if run.pending() is not None:  # its exception was swallowed on the way
                raise run.Escape.from_interrupt(None)
    except run.Escape as esc:
        code = esc.finish()
    except KeyboardInterrupt as err:  # a signal between the command and its return
        code = run.Escape.from_interrupt(err).finish()
    return run.flush_stdout(code)


def _main(argv: list[str] | None) -> int:
    try:
        app(args=argv, prog_name="vsatctl", standalone_mode=True)
    except SystemExit as exc:
        return _exit_code(exc.code)
    except VsatctlError as err:
        print(f"vsatctl: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise
    except OSError as err:  # an output that failed after its checks (disk full, removed folder)
        from ..fileio import describe_os_error

        print(f"vsatctl: error: {describe_os_error(err)}", file=sys.stderr)
        return 2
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
