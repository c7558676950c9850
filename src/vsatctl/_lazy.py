"""Lazy imports: python-control (it pulls in scipy.signal, ~2 s, which the kinematics, the
simulator's inner loop and most commands never need) and a package's public names
(:func:`lazy_names`, PEP 562)."""

from __future__ import annotations

import importlib
import sys
from types import ModuleType


class _LazyModule(ModuleType):
    def __init__(self, name: str):
        super().__init__(name)
        self._name = name
        self._mod = None

    def __getattr__(self, attr: str):
        if attr.startswith("__") and attr.endswith("__"):
            raise AttributeError(attr)
        mod = self.__dict__.get("_mod")
        if mod is None:
            mod = importlib.import_module(self.__dict__["_name"])
            self.__dict__["_mod"] = mod
        return getattr(mod, attr)


control = _LazyModule("control")


class _LazyPackage(ModuleType):
    """A package whose public name is also the name of the submodule defining it
    (``vsatctl.analysis.thesis_tables``, the function of ``analysis/thesis_tables.py``): the
    import system binds the submodule on its package once it has run (``setattr(package,
    "thesis_tables", module)``), whoever imports it, and a bound attribute never reaches the
    PEP-562 ``__getattr__``; this keeps the public name bound instead."""

    def __setattr__(self, name: str, value):
        if (
            isinstance(value, ModuleType)
            and value.__name__ == f"{self.__name__}.{name}"
            and name in self.__dict__.get("_lazy_shadowed", ())
        ):
            value = getattr(value, name)
        super().__setattr__(name, value)


def lazy_names(package: str, where: dict[str, str], namespace: dict):
    """``(__getattr__, __dir__)`` for ``package`` whose public names ``where`` maps to the
    submodule defining each: a name is imported on first use and kept in ``namespace`` (the
    package's globals).  A public name that is also its submodule's name stays the public
    name, in whatever order the two are imported (:class:`_LazyPackage`)."""
    shadowed = frozenset(name for name, mod in where.items() if name == mod)
    if shadowed:
        pkg = sys.modules[package]
        namespace["_lazy_shadowed"] = shadowed
        pkg.__class__ = _LazyPackage
        for name in shadowed:  # a submodule bound before this ran (an import inside it)
            if isinstance(namespace.get(name), ModuleType):
                setattr(pkg, name, namespace[name])

    def __getattr__(name: str):
        mod = where.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{mod}", package), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
