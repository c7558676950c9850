"""Plain JSON values from numpy and dataclass results (no vsatctl imports: every layer may use it).

:func:`to_jsonable`: NaN and infinity become ``None`` (JSON has neither: "not reached" /
"infinite" is ``null``), complex numbers ``[re, im]``, paths strings, numpy scalars and arrays
Python numbers and lists.

:func:`fields_dict`: the body of a result dataclass's ``to_dict`` -- its fields by name, in
order, arrays and tuples as lists and nested results as their own ``to_dict()`` (floats as they
are, NaN included).
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np


def to_jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    if isinstance(obj, Path):
        return str(obj)
    return obj


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    to_dict = getattr(value, "to_dict", None)
    if callable(to_dict) and not isinstance(value, type):
        return to_dict()
    return value


def fields_dict(obj: Any, *, skip: tuple[str, ...] = (), **extra: Any) -> dict:
    """A dataclass's fields by name, in declaration order, then ``extra``.

    An array becomes its ``tolist()``, a tuple or list a list (item by item), a value with a
    ``to_dict()`` (a nested result) that dict; anything else stays as it is.

    Parameters
    ----------
    obj : dataclass instance
        The result.
    skip : tuple of str, optional
        Fields left out.
    **extra
        Entries after the fields (derived values); one named like a field replaces that
        field's value in its place.

    Returns
    -------
    dict
    """
    out = {f.name: _plain(getattr(obj, f.name)) for f in fields(obj) if f.name not in skip}
    out.update(extra)
    return out
