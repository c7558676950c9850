"""Lazy imports: python-control (it pulls in scipy.signal, ~2 s, which the kinematics, the
simulator's inner loop and most commands never need) and a package's public names
(:func:`lazy_names`, PEP 562)."""

from __future__ import annotations

import importlib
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


def lazy_names(package: str, where: dict[str, str], namespace: dict):
    """``(__getattr__, __dir__)`` for ``package`` whose public names ``where`` maps to the
    submodule defining each: a name is imported on first use and kept in ``namespace`` (the
    package's globals)."""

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
