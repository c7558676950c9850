"""`vsatctl report`: the complete design report of an antenna in one command."""

from __future__ import annotations

import sys
import webbrowser
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..report import build_report
from .common import (
    JsonOpt,
    ProfileOpt,
    check_out_dir,
    emit_json,
    get_profile,
    stderr,
    stdout,
)


def report(
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("report"),
    open_: Annotated[bool, typer.Option("--open", help="Open index.html in a browser.")] = False,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Write DIR/index.html (figures in DIR/fig) and DIR/report.json: the whole design study."""
    check_out_dir(out, "--out")
    check_out_dir(out / "fig", "--out")
    prof = get_profile(profile)
    show_bar = not json or sys.stderr.isatty()
    with Progress(
        TextColumn("[bold]report[/] {task.description:<32}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        console=stderr,
        disable=not show_bar,
        transient=False,
    ) as bar:
        task = bar.add_task("starting", total=1)

        def progress(label: str, done: int, total: int) -> None:
            bar.update(task, description=label, completed=done, total=total)

        res = build_report(out, prof, progress=progress)
    if json:
        emit_json(
            {
                "index_html": str(res.index_html),
                "report_json": str(res.report_json),
                "figures": res.n_figures,
                "tables": res.n_tables,
                "seconds": res.seconds,
            }
        )
    else:
        stdout.print(
            f"wrote {res.index_html} ({res.n_figures} figures, {res.n_tables} tables) "
            f"and {res.report_json} in {res.seconds:.1f} s"
        )
    if open_:
        webbrowser.open(res.index_html.resolve().as_uri())
