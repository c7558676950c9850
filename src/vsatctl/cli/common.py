"""Shared CLI plumbing: the --profile option, JSON output, one-line errors."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterator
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
SeedOpt = Annotated[int, Opt("--seed", help="Random seed (same seed, same result).")]
WorkersOpt = Annotated[
    int | None, Opt("--workers", help="Local threads (default: the available cores).")
]
SchedulerOpt = Annotated[
    str | None, Opt("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786.")
]


def _console(err: bool = False) -> Console:
    """Piped output is not cut to 80 columns: a table keeps every number whole."""
    stream = sys.stderr if err else sys.stdout
    tty = hasattr(stream, "isatty") and stream.isatty()
    return Console(stderr=err, highlight=False, width=None if tty else 10_000)


stdout = _console()
stderr = _console(err=True)


def get_profile(path: Path | None) -> Profile:
    return load_profile(path)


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


def parse_floats(name: str, text: str, count: tuple[int, ...]) -> list[float]:
    """Parse 'A,B,C' into floats, checking the count and finiteness."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise ConfigError(
            f"{name} must be {_count_text(count)} comma-separated numbers, got {text!r}"
        ) from None
    if len(vals) not in count:
        raise ConfigError(
            f"{name} must be {_count_text(count)} comma-separated numbers, got {text!r}"
        )
    if not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name} must be finite numbers, got {text!r}")
    return vals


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
