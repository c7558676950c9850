"""`vsatctl --version` / `-V`, shell completion out of process, no private typer/click import,
and the declared dependency floors against the installed versions (issue 28, item 5)."""

import ast
import importlib.metadata as md
import os
import pathlib
import subprocess
import sys
import tomllib

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

ROOT = pathlib.Path(__file__).resolve().parents[1]
MAIN = ROOT / "src" / "vsatctl" / "cli" / "main.py"

#: an import name whose distribution is declared under another name (an extra's dependency)
DECLARED_AS = {"distributed": "dask"}


def _vsatctl(*args, env=None, timeout=60):
    full = {**os.environ, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "vsatctl", *args],
        capture_output=True, text=True, timeout=timeout, env=full,
    )


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _requirements():
    project = _pyproject()["project"]
    reqs = [Requirement(r) for r in project["dependencies"]]
    for extra in project["optional-dependencies"].values():
        reqs += [Requirement(r) for r in extra]
    return reqs


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_flag_prints_the_installed_version_and_exits_0(flag):
    r = _vsatctl(flag)
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"vsatctl {md.version('vsatctl')}\n"
    assert r.stderr == ""


def test_installed_version_is_the_pyproject_version():
    assert md.version("vsatctl") == _pyproject()["project"]["version"]


def test_show_completion_prints_a_bash_script_out_of_process():
    r = _vsatctl("--show-completion", "bash", env={"SHELL": "/bin/bash"})
    assert r.returncode == 0, r.stderr
    assert "_VSATCTL_COMPLETE=complete_bash" in r.stdout
    assert "complete -o default -F _vsatctl_completion vsatctl" in r.stdout


@pytest.mark.parametrize(
    ("words", "cword", "expected"),
    [
        ("vsatctl si", "1", {"simulate"}),
        ("vsatctl fi", "1", {"filter", "firmware"}),
        ("vsatctl kinematics --ele", "2", {"--elevation"}),
    ],
)
def test_bash_completion_completes_commands_and_options(words, cword, expected):
    r = _vsatctl(env={"_VSATCTL_COMPLETE": "complete_bash", "COMP_WORDS": words,
                      "COMP_CWORD": cword})
    assert r.returncode == 0, r.stderr
    assert set(r.stdout.split()) == expected


def test_install_completion_writes_under_home(tmp_path):
    r = _vsatctl("--install-completion", "bash", env={"SHELL": "/bin/bash", "HOME": str(tmp_path)})
    assert r.returncode == 0, r.stderr
    script = tmp_path / ".bash_completions" / "vsatctl.sh"
    assert "_VSATCTL_COMPLETE" in script.read_text()
    assert str(script) in (tmp_path / ".bashrc").read_text()


def test_cli_main_imports_no_private_module():
    tree = ast.parse(MAIN.read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
    private = [m for m in names if m != "__future__" and any(p[0] == "_" for p in m.split("."))]
    assert private == []


def test_every_dependency_has_a_floor_the_installed_version_meets():
    problems = []
    for req in _requirements():
        floors = [s.version for s in req.specifier if s.operator == ">="]
        if not floors:
            problems.append(f"{req}: no >= floor")
            continue
        installed = md.version(req.name)
        if not req.specifier.contains(installed, prereleases=True):
            problems.append(f"{req}: installed {installed}")
    assert problems == []


def test_floors_are_not_older_than_the_tested_major_minor():
    """A floor is a version the tests run on: at least the installed one's major.minor."""
    stale = []
    for req in _requirements():
        installed = Version(md.version(req.name)).release[:2]
        floor = max(Version(s.version) for s in req.specifier if s.operator == ">=")
        if floor.release[:2] < installed:
            stale.append(f"{req} (tested: {md.version(req.name)})")
    assert stale == []


def test_every_third_party_import_of_the_package_is_declared():
    declared = {req.name.lower().replace("_", "-") for req in _requirements()}
    dists = md.packages_distributions()
    missing = set()
    for path in (ROOT / "src" / "vsatctl").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                tops = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops = [node.module.split(".")[0]]
            else:
                continue
            for top in tops:
                if top in sys.stdlib_module_names or top == "vsatctl":
                    continue
                names = [DECLARED_AS.get(top, d) for d in dists.get(top, [top])]
                if not any(n.lower().replace("_", "-") in declared for n in names):
                    missing.add(f"{top} ({path.relative_to(ROOT)})")
    assert sorted(missing) == []
