"""The packages' lazy public names (PEP 562, vsatctl._lazy.lazy_names) out of process, in the
import orders a user's process takes: an in-process test sees whatever the earlier tests
imported (issue 28: `vsatctl analyze --thesis-tables` crashed with "'module' object is not
callable" while the in-process CLI tests passed)."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import vsatctl
import vsatctl.analysis

LAZY_PACKAGES = {"vsatctl": vsatctl._SOURCES, "vsatctl.analysis": vsatctl.analysis._WHERE}


def run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_thesis_tables_command_runs_as_a_real_process():
    """The README's command, as a user runs it (the CLI imports ThesisTable before
    thesis_tables: the submodule thesis_tables was bound over the function)."""
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", "analyze", "--thesis-tables", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert json.loads(r.stdout)["tables"]


def shadowing_names():
    """(package, public name) pairs whose name is also a submodule of the package."""
    out = []
    for package, where in LAZY_PACKAGES.items():
        subs = {m.name for m in pkgutil.iter_modules(sys.modules[package].__path__)}
        out += [(package, name) for name in sorted(set(where) & subs)]
    return out


def test_a_public_name_that_is_a_submodule_is_the_public_name_in_any_import_order():
    pairs = shadowing_names()
    assert ("vsatctl.analysis", "thesis_tables") in pairs
    for package, name in pairs:
        where = LAZY_PACKAGES[package]
        mod = where[name]
        sibling = [other for other, m in where.items() if m == mod and other != name][:1]
        for first in (
            # the submodule first (directly, or for another of its names), then the name
            f"import {package}.{mod}",
            f"from {package}.{mod} import {name} as _x",
            *(f"from {package} import {other}" for other in sibling),
            "",  # the name first, then the submodule
        ):
            code = (
                "import types\n"
                f"{first}\n"
                f"from {package} import {name} as value\n"
                f"import {package}.{mod}\n"
                f"import {package} as pkg, vsatctl\n"
                f"values = [value, getattr(pkg, {name!r})]\n"
                f"values += [getattr(vsatctl, {name!r})] * ({name!r} in vsatctl._SOURCES)\n"
                "assert not any(isinstance(v, types.ModuleType) for v in values), values\n"
            )
            r = run_python(code)
            assert r.returncode == 0, (first, r.stderr[-1500:])
