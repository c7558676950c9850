"""`vsatctl --help` lists every command without importing any command module (issue 12, 5c)."""

import importlib
import subprocess
import sys

import pytest
import typer

from vsatctl.cli.main import COMMANDS


def _command(name):
    module, attr, kind, _ = COMMANDS[name]
    obj = getattr(importlib.import_module(f"vsatctl.cli.{module}"), attr)
    if kind == "group":
        return typer.main.get_command(obj)
    single = typer.Typer()
    single.command(name)(obj)
    return typer.main.get_command(single)


@pytest.mark.parametrize("name", list(COMMANDS))
def test_listed_help_is_the_commands_own_first_sentence(name):
    assert COMMANDS[name][3] == _command(name).get_short_help_str(1000)


def test_root_help_imports_no_command_module():
    code = (
        "import sys\n"
        "from vsatctl.cli.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "mods = [m for m in sys.modules if m.startswith('vsatctl.cli.') and m.endswith('_cmd')]\n"
        "heavy = [m for m in ('matplotlib', 'scipy', 'control', 'numba') if m in sys.modules]\n"
        "print(mods, heavy)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip().endswith("[] []"), out
    listed = [ln.split()[0] for ln in out.split("Commands:")[1].splitlines()[1:-1] if ln.strip()]
    assert listed == list(COMMANDS)
