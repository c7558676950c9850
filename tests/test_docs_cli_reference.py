"""docs/cli-reference.md is generated from the commands' own --help and kept current."""

import importlib.util
import pathlib
import subprocess
import sys

from vsatctl.cli.main import COMMANDS

ROOT = pathlib.Path(__file__).resolve().parents[1]
GEN = ROOT / "docs" / "gen_cli_reference.py"
PAGE = ROOT / "docs" / "cli-reference.md"


def _generator():
    spec = importlib.util.spec_from_file_location("gen_cli_reference", GEN)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_cli_reference_is_current():
    """Regenerated out of process (its own terminal, its own imports): equal to the page."""
    r = subprocess.run([sys.executable, str(GEN), "--check"], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, (r.stderr or r.stdout) + " -- run: python docs/gen_cli_reference.py"


def test_cli_reference_has_every_command_and_subcommand():
    text = _generator().render()
    for name in COMMANDS:
        assert f"## `vsatctl {name}`" in text
    for sub in ("profile show", "kinematics table", "filter notch", "identify openloop",
                "experiment impulse", "firmware pil"):
        assert f"## `vsatctl {sub}`" in text


def test_a_stale_page_is_caught(tmp_path, monkeypatch):
    gen = _generator()
    stale = tmp_path / "cli-reference.md"
    stale.write_text(gen.render().replace("--json", "--jsn", 1))
    monkeypatch.setattr(gen, "OUT", stale)
    assert gen.main(["--check"]) == 1
    stale.write_text(gen.render())
    assert gen.main(["--check"]) == 0
