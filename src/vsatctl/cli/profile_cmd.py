"""`vsatctl profile show|export`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import ConfigError, ProfileError
from ..fileio import read_bounded_text, write_text_atomic
from ..profile import builtin_profile_text
from .common import JsonOpt, ProfileOpt, check_out_path, emit_json, get_profile, stdout

app = typer.Typer(
    help="Show or export the antenna profile.", no_args_is_help=True, rich_markup_mode=None
)


@app.command("show")
def show(profile: ProfileOpt = None, json: JsonOpt = False) -> None:
    """Print every field of the profile, grouped by section."""
    prof = get_profile(profile)
    data = prof.to_dict()
    if json:
        emit_json(data)
        return
    t = Table(title=f"profile {prof.name}", header_style="bold")
    t.add_column("section")
    t.add_column("field")
    t.add_column("value", justify="right")
    for section, fields in data.items():
        for i, (k, v) in enumerate(fields.items()):
            t.add_row(section if i == 0 else "", k, f"{v:g}" if isinstance(v, float) else str(v))
    stdout.print(t)


@app.command("export")
def export(
    path: Annotated[Path, typer.Argument(help="Where to write the editable TOML copy.")],
    profile: ProfileOpt = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Write an editable copy of the profile (the built-in one keeps its comments)."""
    if path.exists() and not path.is_dir() and not force:
        raise ConfigError(f"{path} exists; pass --force to overwrite it")
    check_out_path(path, "profile export")
    if profile is None:
        text = builtin_profile_text()
    else:
        get_profile(profile)  # validate before copying
        text = read_bounded_text(profile, "profile", error=ProfileError)
    write_text_atomic(path, text)
    typer.echo(f"wrote {path}", err=True)
