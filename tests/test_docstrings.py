"""The public API's docstrings follow numpydoc (issue 28 item 6), in the spirit of
python-control's ``control/tests/docstrings_test.py``.

For every name in ``vsatctl.__all__`` and every public method of a public class:

* the docstring exists;
* a ``Parameters`` section lists exactly the signature's parameters, in order (``self`` and
  ``cls`` excluded; ``*args`` / ``**kwargs`` are documented as such, or absent), each with a
  description;
* a callable that returns a value (a return annotation other than ``None``, or a ``return``
  with a value in its body) has a ``Returns`` (or ``Yields``) section;
* a callable whose own body raises a vsatctl error has a ``Raises`` section.

A class is checked through its constructor's signature (its fields for a dataclass); an
exception class needs only its docstring; properties need a docstring.
"""

from __future__ import annotations

import ast
import inspect
import re
import textwrap

import pytest

import vsatctl

_SECTION = re.compile(r"^([A-Z][A-Za-z ]+)\n-{3,}\s*$", re.M)
# "name : type", "name", "*args", "a, b : type"
_PARAM = re.compile(
    r"^(\*{0,2}[A-Za-z_][A-Za-z0-9_]*(?:\s*,\s*\*{0,2}[A-Za-z_][A-Za-z0-9_]*)*)"
    r"\s*(?::.*)?$"
)
_ERRORS = {"VsatctlError", "ProfileError", "OutOfRangeError", "DataError", "ConfigError"}


def sections(doc: str) -> dict[str, str]:
    """The numpydoc sections of ``doc``: title -> body (dedented)."""
    doc = inspect.cleandoc(doc)
    heads = list(_SECTION.finditer(doc))
    out = {"": doc[: heads[0].start()] if heads else doc}
    for i, m in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        out[m.group(1).strip()] = textwrap.dedent(doc[m.end() : end]).strip("\n")
    return out


def documented_parameters(body: str) -> list[tuple[str, str]]:
    """``(name, description)`` of each entry of a Parameters section (``*args`` keeps its
    stars; ``a, b : float`` gives two)."""
    entries: list[tuple[str, list[str]]] = []
    for line in body.splitlines():
        if line and not line[0].isspace():
            m = _PARAM.match(line.strip())
            if m is None:
                entries.append((line.strip(), []))
                continue
            names = [n.strip() for n in m.group(1).split(",")]
            entries.extend((n, []) for n in names)
            shared = entries[-1][1]
            for k in range(len(names)):
                entries[-1 - k] = (entries[-1 - k][0], shared)
        elif entries and line.strip():
            entries[-1][1].append(line.strip())
    return [(n, " ".join(d)) for n, d in entries]


def signature_parameters(obj) -> list[str]:
    """The parameters a docstring must list: ``*args`` and ``**kwargs`` keep their stars."""
    names = []
    for i, p in enumerate(inspect.signature(obj).parameters.values()):
        if i == 0 and p.name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            names.append("*" + p.name)
        elif p.kind is p.VAR_KEYWORD:
            names.append("**" + p.name)
        else:
            names.append(p.name)
    return names


def _own_body(func) -> ast.AST | None:
    try:
        src = textwrap.dedent(inspect.getsource(inspect.unwrap(func)))
    except (OSError, TypeError):
        return None
    tree = ast.parse(src)
    return tree.body[0] if tree.body else None


def _walk_own(node):
    """The nodes of a function's body, not those of the functions and classes it defines."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda | ast.ClassDef):
            continue
        yield child
        yield from _walk_own(child)


def returns_value(func) -> bool:
    ann = inspect.signature(func).return_annotation
    if ann in (None, "None"):
        return False
    fn = _own_body(func)
    if fn is None:
        return ann is not inspect.Signature.empty
    for node in _walk_own(fn):
        if isinstance(node, ast.Return) and node.value is not None:
            if not (isinstance(node.value, ast.Constant) and node.value.value is None):
                return True
        if isinstance(node, ast.Yield | ast.YieldFrom):
            return True
    return ann is not inspect.Signature.empty


def raises_error(func) -> bool:
    """Its own body raises one of vsatctl's errors (a bare ``raise`` re-raises)."""
    fn = _own_body(func)
    if fn is None:
        return False
    for node in _walk_own(fn):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            exc_name = exc.attr if isinstance(exc, ast.Attribute) else getattr(exc, "id", "")
            if exc_name in _ERRORS:
                return True
    return False


def check(obj, *, name: str, is_class: bool = False) -> list[str]:
    """The ways ``obj``'s docstring falls short (empty: none)."""
    doc = obj.__doc__
    if not doc or not doc.strip():
        return [f"{name}: no docstring"]
    problems = []
    sec = sections(doc)
    try:
        want = signature_parameters(obj)
    except (TypeError, ValueError):
        want = []
    if want or "Parameters" in sec:
        got = documented_parameters(sec.get("Parameters", ""))
        names = [n for n, _ in got]
        if "Parameters" not in sec:
            problems.append(f"{name}: no Parameters section for {want}")
        elif [n.lstrip("*") for n in names] != [n.lstrip("*") for n in want]:
            problems.append(f"{name}: Parameters lists {names}, the signature has {want}")
        problems += [f"{name}: parameter {n!r} has no description" for n, d in got if not d]
    if not is_class and returns_value(obj) and not ({"Returns", "Yields"} & set(sec)):
        problems.append(f"{name}: returns a value but has no Returns section")
    if not is_class and raises_error(obj) and "Raises" not in sec:
        problems.append(f"{name}: raises but has no Raises section")
    return problems


def public_methods(cls) -> list[tuple[str, object, bool]]:
    """``(name, callable, is_property)`` of the public methods ``cls`` defines (or inherits
    from a vsatctl base)."""
    out, seen = [], set()
    for klass in cls.__mro__:
        if not klass.__module__.startswith("vsatctl"):
            continue
        for attr, raw in vars(klass).items():
            if attr.startswith("_") or attr in seen:
                continue
            seen.add(attr)
            if isinstance(raw, property):
                out.append((attr, raw, True))
            elif isinstance(raw, staticmethod | classmethod):
                out.append((attr, getattr(cls, attr), False))
            elif inspect.isfunction(raw):
                out.append((attr, raw, False))
    return out


def _targets():
    for name in vsatctl.__all__:
        obj = getattr(vsatctl, name)
        if inspect.isclass(obj) or callable(obj):
            yield name, obj


def _class_problems(name, cls) -> list[str]:
    if issubclass(cls, BaseException):
        return [] if (cls.__doc__ or "").strip() else [f"{name}: no docstring"]
    problems = check(cls, name=name, is_class=True)
    for attr, meth, is_prop in public_methods(cls):
        label = f"{name}.{attr}"
        if is_prop:
            if not (meth.__doc__ or "").strip():
                problems.append(f"{label}: property without a docstring")
            continue
        problems += check(meth, name=label)
    return problems


@pytest.mark.parametrize("name", [n for n, _ in _targets()])
def test_public_docstring(name):
    obj = getattr(vsatctl, name)
    problems = _class_problems(name, obj) if inspect.isclass(obj) else check(obj, name=name)
    assert not problems, "\n".join(problems)


# --- the checker itself ------------------------------------------------------------------------


def _documented(a: float, b: int = 1) -> float:
    """Sum.

    Parameters
    ----------
    a : float
        The first [deg].
    b : int, optional
        The second [BITS].

    Returns
    -------
    float
        ``a + b`` [deg].
    """
    return a + b


def test_checker_accepts_a_documented_function():
    assert check(_documented, name="ok") == []


def test_checker_catches_an_undocumented_parameter():
    def added(a: float, b: int = 1, c: float = 0.0) -> float:
        return a + b + c

    added.__doc__ = _documented.__doc__
    assert any("'c'" in p or "c']" in p for p in check(added, name="added"))


def test_checker_catches_a_missing_returns_section_and_raises():
    def f(a: float) -> float:
        """Check.

        Parameters
        ----------
        a : float
            Value.
        """
        if a < 0:
            raise vsatctl.ConfigError("negative")
        return a

    problems = check(f, name="f")
    assert any("Returns" in p for p in problems)
    assert any("Raises" in p for p in problems)


def test_checker_wants_var_arguments_documented():
    def f(*paths, **kw) -> None:
        """Check.

        Parameters
        ----------
        *paths : str
            Files.
        """

    assert any("**kw" in p for p in check(f, name="f"))
