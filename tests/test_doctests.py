"""The docstrings' examples run (issue 28): every module of vsatctl whose source has a
``>>>`` example is imported and its doctests run, one test per module; and importing every
module of vsatctl is quick and has no side effects (no output, files, threads), in a fresh
process.

Not pytest's --doctest-modules: in the configuration it would add the doctests to every
targeted run (``pytest tests/test_x.py``); here they are tests like the others (``-k
doctest``).
"""

from __future__ import annotations

import doctest
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import vsatctl

PACKAGE_DIR = Path(vsatctl.__file__).parent
#: modules that act when imported (``python -m vsatctl`` runs the command line)
NOT_IMPORTABLE = {"vsatctl.__main__"}
OPTIONS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def module_names() -> list[str]:
    """Every module of the vsatctl source tree, by its file (nothing imported)."""
    names = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names.append(".".join(parts))
    return [n for n in names if n not in NOT_IMPORTABLE]


def module_path(name: str) -> Path:
    base = PACKAGE_DIR.parent.joinpath(*name.split("."))
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


WITH_EXAMPLES = [n for n in module_names() if ">>>" in module_path(n).read_text("utf-8")]


def test_the_examples_are_found():
    assert len(WITH_EXAMPLES) >= 11, WITH_EXAMPLES


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_doctests(name):
    try:
        module = importlib.import_module(name)
    except ImportError as exc:  # an optional dependency (the test extras install them all)
        pytest.skip(f"{name} needs {exc.name or exc}")
    tests = [t for t in doctest.DocTestFinder().find(module, name) if t.examples]
    assert tests, f"{name}: its '>>>' lines are not in any docstring doctest finds"
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    out: list[str] = []
    for t in tests:
        runner.run(t, out=out.append)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, "".join(out)


IMPORT_ALL = """
import importlib, json, os, sys, threading, time
names = json.loads(sys.argv[1])
t0 = time.perf_counter()
for n in names:
    importlib.import_module(n)
print(json.dumps({"seconds": time.perf_counter() - t0, "threads": threading.active_count(),
                  "files": sorted(os.listdir("."))}))
"""


def test_importing_every_module_is_quick_and_has_no_side_effects(tmp_path):
    names = module_names()
    assert len(names) > 100
    r = subprocess.run(
        [sys.executable, "-c", IMPORT_ALL, json.dumps(names)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stderr == ""
    *printed, last = r.stdout.splitlines()
    assert printed == []  # nothing printed on import
    d = json.loads(last)
    assert d["files"] == [] and d["threads"] == 1
    # about 3 s on an idle machine (numba, scipy, python-control, matplotlib, typer): a module
    # that computes on import would show here
    assert d["seconds"] < 60, d
