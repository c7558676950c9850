"""The layers of docs/architecture.md, checked on the imports as they run: a module imports at
module level only from layers below its own (imports inside a function, run on first use, are
the documented exceptions and are not module-level)."""

from __future__ import annotations

import ast
from pathlib import Path

import vsatctl

ROOT = Path(vsatctl.__file__).parent

#: the layer of each top-level module or package (lower imports nothing higher)
RANK = {
    "errors": 0,
    **dict.fromkeys(("fileio", "jsonable", "_jit", "_lazy", "_docfill", "linkage_math"), 0.5),
    "profile": 1,
    "units": 2, "beam": 2,
    "kinematics": 3,
    "pointing": 4, "plant": 4, "control": 4,
    "loop": 5,
    "sim": 6,
    "analysis": 7, "ident": 7,
    "design": 8, "firmware": 8,
    "figures": 9, "server": 9, "export": 9,
    "report": 10,
    "cli": 11,
    "__main__": 12, "__init__": 12,
}  # fmt: skip
#: modules of one layer unit
UNIT = {"kinematics_results": "kinematics", "kinematics_sweep": "kinematics",
        "profile_rules": "profile"}


def _unit(dotted: str) -> str:
    parts = dotted.split(".")
    name = parts[1] if len(parts) > 1 else "__init__"
    return UNIT.get(name, name)


def _module_level_imports(path: Path, package: str):
    tree = ast.parse(path.read_text())
    nodes = []
    for node in tree.body:
        nodes.extend(ast.walk(node) if isinstance(node, ast.If | ast.Try) else [node])
    for n in nodes:
        if not (isinstance(n, ast.ImportFrom) and n.level):
            continue
        base = package.split(".")[: len(package.split(".")) - (n.level - 1)]
        if n.module:
            yield ".".join([*base, n.module])
        else:
            yield from (".".join([*base, a.name]) for a in n.names)


def _edges():
    for p in sorted(ROOT.rglob("*.py")):
        rel = p.relative_to(ROOT.parent).with_suffix("").parts
        mod = ".".join(rel[:-1] if rel[-1] == "__init__" else rel)
        package = mod if p.name == "__init__.py" else mod.rsplit(".", 1)[0]
        for target in _module_level_imports(p, package):
            yield mod, target


def test_every_module_level_import_runs_down_the_layers():
    upward = []
    for mod, target in _edges():
        a, b = _unit(mod), _unit(target)
        if a == b or mod == "vsatctl":
            continue
        assert a in RANK and b in RANK, f"{mod} -> {target}: give {a!r}/{b!r} a layer"
        if RANK[b] >= RANK[a]:
            upward.append(f"{mod} -> {target}")
    assert not upward, upward


def test_the_check_would_catch_an_upward_import(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text("from ..cli import main\n")
    assert list(_module_level_imports(bad, "vsatctl.plant")) == ["vsatctl.cli"]
    assert RANK[_unit("vsatctl.cli")] > RANK[_unit("vsatctl.plant.body")]
