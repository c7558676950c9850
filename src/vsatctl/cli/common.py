"""Shared CLI plumbing: the --profile option, option groups, JSON output, one-line errors."""

from __future__ import annotations

import functools
import inspect
import json
import math
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from ..errors import ConfigError
from ..fileio import check_writable_dir, check_writable_output, read_toml  # noqa: F401
from ..jsonable import to_jsonable
from ..profile import Profile, load_profile

ProfileOpt = Annotated[
    Path | None,
    typer.Option(
        "--profile", help="Antenna profile TOML (default: the built-in SF1200).", show_default=False
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Overwrite the --write-profile file.")]
FIGURE_SUFFIXES = (".png", ".svg")


def _check_plot(path: Path | None) -> Path | None:
    """--plot is checked when parsed, so a long run never ends on an unwritable figure."""
    if path is not None:
        if path.suffix.lower() not in FIGURE_SUFFIXES:
            raise ConfigError(
                f"--plot {path}: the figure format is taken from the extension; "
                f"use {' or '.join(FIGURE_SUFFIXES)}"
            )
        check_out_path(path, "--plot")
    return path


PlotOpt = Annotated[
    Path | None,
    typer.Option("--plot", help="Write a figure (PNG or SVG by extension).", callback=_check_plot),
]


Opt = typer.Option
#: an optional float option's type
F = float | None
#: an optional str option's type
S = str | None


def option(kind, *flags: str, **kw):
    """``Annotated[kind, typer.Option(*flags, **kw)]``: an option's type and declaration."""
    return Annotated[kind, Opt(*flags, **kw)]

SeedOpt = Annotated[int, Opt("--seed", help="Random seed (same seed, same result).")]
WorkersOpt = Annotated[
    int | None, Opt("--workers", help="Local threads (default: the available cores).")
]
SchedulerOpt = Annotated[
    str | None, Opt("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786.")
]


#: a run's metric -> (its row's label, unit) in the tables of simulate and montecarlo, in
#: simulate's order; the table fills in ``{band}`` (the % band) and ``{band_deg}``
METRIC_LABELS = {
    "overshoot_pct": ("overshoot", "%"),
    "overshoot_deg": ("overshoot", "deg"),
    "rise_time_s": ("rise time 10-90 %", "s"),
    "settling_time_s": ("settling time ({band:g} %)", "s"),
    "settling_abs_s": ("settling time (+/-{band_deg:g} deg)", "s"),
    "boresight_overshoot_deg": ("boresight overshoot (rigid + feedhorn)", "deg"),
    "boresight_overshoot_db": ("  its pointing loss (Tx)", "dB"),
    "boresight_residual_deg": ("boresight residual after settling", "deg"),
    "boresight_residual_db": ("  its pointing loss (Tx)", "dB"),
    "boresight_settling_s": ("boresight settling (+/-{band_deg:g} deg)", "s"),
    "boresight_final_error_deg": ("boresight final error", "deg"),
    "settled": ("settled", ""),
    "steady_state_error_bits": ("steady-state error", "BITS"),
    "final_error_bits": ("final error", "BITS"),
    "final_error_deg": ("final error", "deg"),
    "final_bits": ("final position", "BITS"),
    "peak_speed_bits_s": ("peak speed", "BITS/s"),
    "end_stop_s": ("time at an end stop", "s"),
    "feedhorn_residual_mm": ("feedhorn residual (tip)", "mm"),
    "feedhorn_residual_deg": ("feedhorn residual (its angle)", "deg"),
    "peak_u_bits": ("peak calculated input", "bits"),
    "peak_u_applied_bits": ("peak applied input", "bits"),
    "saturated_s": ("time in saturation", "s"),
    "residual_oscillation_bits": ("residual oscillation (p-p)", "BITS"),
    "residual_deflection_mm": ("residual feedhorn deflection", "mm"),
    "stalled_at_s": ("stall stop at", "s"),
    "peak_current_a": ("peak armature current", "A"),
    "rms_current_a": ("rms armature current", "A"),
    "winding_temp_rise_c": ("winding temperature rise", "C"),
    "time_optimal_s": ("time-optimal bound (rest to rest)", "s"),
    "time_optimal_band_s": ("time-optimal bound (+/-{band_deg:g} deg)", "s"),
    "time_ratio": ("settling time / bound", "-"),
}
#: the feedhorn's figures: "n/a" on a rigid plant (there is no feedhorn mode)
FEEDHORN_METRICS = ("feedhorn_residual_mm", "feedhorn_residual_deg", "residual_deflection_mm")


def metric_rows(*rows: str | tuple[str, str, str]) -> tuple[tuple[str, str, str], ...]:
    """A table's (metric, label, unit) rows: a metric's name takes its :data:`METRIC_LABELS`,
    a (metric, label, unit) stands as given."""
    return tuple((r, *METRIC_LABELS[r]) if isinstance(r, str) else r for r in rows)


class _Console(Console):
    """rich's Console, but a closed pipe is a ``BrokenPipeError`` for :mod:`vsatctl.cli.run`
    to end quietly with exit 0 (rich's own handling exits 1)."""

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise BrokenPipeError


def _console(err: bool = False) -> Console:
    """Piped output is not cut to 80 columns: a table keeps every number whole."""
    stream = sys.stderr if err else sys.stdout
    tty = stream is not None and hasattr(stream, "isatty") and stream.isatty()
    return _Console(stderr=err, highlight=False, width=None if tty else 10_000)


stdout = _console()
stderr = _console(err=True)


def get_profile(path: Path | None) -> Profile:
    return load_profile(path)


def write_profile_option(opts: Any, updates: dict, note: str) -> str | None:
    """--write-profile: a copy of the profile (``opts.profile``, None for the built-in) with
    the identified ``updates`` and ``note``, at ``opts.write_profile`` (``opts.force``:
    overwrite it); its path, or None without the option."""
    if opts.write_profile is None:
        return None
    from ..ident.profile_write import write_identified_profile

    write_identified_profile(
        opts.write_profile, updates, base=opts.profile, note=note, force=opts.force
    )
    return str(opts.write_profile)


def emit_json(obj: Any) -> None:
    """Write one JSON object on stdout (NaN becomes null)."""
    sys.stdout.write(json.dumps(to_jsonable(obj), allow_nan=False) + "\n")
    sys.stdout.flush()


def fmt(value: Any, digits: int = 4) -> str:
    """Human formatting: NaN -> 'not reached', bool -> yes/no, floats to `digits` significant."""
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        if not math.isfinite(float(value)):
            return "not reached"
        return f"{float(value):.{digits}g}"
    return str(value)


def kv_table(title: str, rows: list[tuple[str, Any, str]], digits: int = 5) -> Table:
    """A two/three column table of (quantity, value, unit)."""
    t = Table(title=title, show_header=True, header_style="bold")
    t.add_column("quantity")
    t.add_column("value", justify="right", overflow="fold")
    t.add_column("unit")
    for name, value, unit in rows:
        t.add_row(name, fmt(value, digits), unit)
    return t


#: a number as typed on a command line: ASCII digits, an optional point and exponent (Python's
#: float() also reads full-width and other scripts' digits and "1_0")
_PLAIN_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity|nan)", re.I)


def plain_float(text: str) -> float:
    """``float(text)`` for a plain ASCII number only (ValueError otherwise): ``"４５"``, ``"٤٥"``
    and ``"1_0"`` are not another site's 45 and 10."""
    t = text.strip()
    if not t.isascii() or not _PLAIN_NUMBER.fullmatch(t):
        raise ValueError(f"not a plain number: {text!r}")
    return float(t)


#: one label of a host name (RFC 1123): 1..63 letters, digits and hyphens, no hyphen at an end
_HOST_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


def check_host(flag: str, host: str) -> str:
    """An IP address or a host name of ASCII labels (1..63 characters each, 253 in all;
    an international name in its xn-- form): anything else is one line naming ``flag``."""
    import ipaddress

    try:
        ipaddress.ip_address(host[1:-1] if host[:1] + host[-1:] == "[]" else host)
        return host
    except ValueError:
        pass
    name = host[:-1] if host.endswith(".") else host
    if not (0 < len(name) <= 253 and all(_HOST_LABEL.fullmatch(x) for x in name.split("."))):
        shown = host if len(host) <= 80 else host[:77] + "..."
        raise ConfigError(
            f"{flag} must be an IP address or a host name of labels of 1..63 letters, digits "
            f"or '-' (253 characters at most; an international name as xn--...), got {shown!r}"
        )
    return host


def parse_floats(name: str, text: str, count: tuple[int, ...]) -> list[float]:
    """Parse 'A,B,C' into floats, checking the count and finiteness."""
    try:
        vals = [plain_float(p) for p in text.split(",")]
    except ValueError:
        vals = None
    if vals is None or len(vals) not in count:
        raise ConfigError(
            f"{name} must be {_count_text(count)} comma-separated numbers, got {text!r}"
        )
    if not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name} must be finite numbers, got {text!r}")
    return vals


#: one option of a group: (parameter name, ``Annotated`` type, default)
OptionSpec = tuple[str, Any, Any]


def option_group(name: str, options: Sequence[OptionSpec], pack: Callable[..., Any] = dict):
    """A decorator putting ``options``, in order, into a command's signature in place of its
    parameter ``name`` (typer reads the new signature, so ``--help`` lists them there); the
    command receives ``pack(**values)`` (a dict by default; ``types.SimpleNamespace`` gives
    attribute access) as ``name``.

    Every parameter becomes keyword-only (typer passes them so), which lets a group of
    defaulted options stand before a required one.  Groups stack (one decorator each).
    """
    keys = [key for key, _, _ in options]

    def decorate(func):
        sig = inspect.signature(func, eval_str=True)
        if name not in sig.parameters:
            raise TypeError(f"{func.__name__} has no parameter {name!r} for its option group")
        params = []
        for p in sig.parameters.values():
            if p.name != name:
                params.append(p)
                continue
            params += [
                inspect.Parameter(key, inspect.Parameter.KEYWORD_ONLY, default=default,
                                  annotation=annotation)
                for key, annotation, default in options
            ]  # fmt: skip
        params = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in params]

        @functools.wraps(func)
        def command(*args, **kwargs):
            group = {key: kwargs.pop(key) for key in keys if key in kwargs}
            return func(*args, **{name: pack(**group)}, **kwargs)

        command.__signature__ = sig.replace(parameters=params)
        command.__annotations__ = {p.name: p.annotation for p in params} | {
            "return": sig.return_annotation
        }
        return command

    return decorate


def spec_options(table: dict[str, tuple[str, str]]):
    """An :func:`option_group` ``specs`` of optional float options, one per ``table`` entry
    (option name -> (spec field, help); the flag is the name with dashes, ``--max-u``); the
    command receives ``{spec field: value}`` of the ones given."""

    def given(**values):
        return {table[k][0]: v for k, v in values.items() if v is not None}

    options = [
        (key, Annotated[F, Opt("--" + key.replace("_", "-"), help=help_)], None)
        for key, (_, help_) in table.items()
    ]
    return option_group("specs", options, pack=given)


def _count_text(count: tuple[int, ...]) -> str:
    return " or ".join(str(c) for c in count)


def check_out_path(path: Path, what: str) -> Path:
    """An output file that can be written: tried now (created, or opened for appending), so a
    long run never ends on an unwritable path."""
    return check_writable_output(path, what)


def check_out_dir(path: Path, what: str) -> Path:
    """An output folder in which files can be created (made now if it does not exist)."""
    return check_writable_dir(path, what)


def out_file_callback(what: str):
    """A typer callback checking an output file option when parsed."""

    def check(path: Path | None) -> Path | None:
        return None if path is None else check_writable_output(path, what)

    return check


def out_dir_callback(what: str):
    """A typer callback checking an output folder option when parsed."""

    def check(path: Path | None) -> Path | None:
        return None if path is None else check_writable_dir(path, what)

    return check


@contextmanager
def progress_bar(json: bool) -> Iterator[Callable[[str, int, int], None] | None]:
    """A progress bar on stderr while a long run goes (transient with ``--json``), or None when
    no one sees it (``--json`` into a pipe).  Yields ``update(stage, done, total)``: the bar
    starts with the first update, after every input was validated, so a bad option stays a
    one-line error; each stage is a row."""
    if json and not sys.stderr.isatty():
        yield None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    bar = Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=stderr,
        transient=json,
    )
    tasks: dict[str, Any] = {}

    def update(stage: str, done: int, total: int) -> None:
        if not tasks:
            bar.start()
        if stage not in tasks:
            tasks[stage] = bar.add_task(stage, total=total)
        bar.update(tasks[stage], completed=done, total=total)

    try:
        yield update
    finally:
        bar.stop()
