"""``vsatctl.jsonable.fields_dict``: the shared body of the result dataclasses' ``to_dict``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsatctl.jsonable import fields_dict


@dataclass(frozen=True)
class _Inner:
    x: float

    def to_dict(self) -> dict:
        return {"x": self.x}


@dataclass(frozen=True)
class _Outer:
    name: str
    values: np.ndarray
    limits: tuple[float, float]
    inner: _Inner
    items: tuple[_Inner, ...]
    missing: float = math.nan


def test_fields_in_order_made_plain():
    o = _Outer("a", np.array([1.0, 2.0]), (0.1, 0.9), _Inner(3.0), (_Inner(1.0), _Inner(2.0)))
    d = fields_dict(o)
    assert list(d) == ["name", "values", "limits", "inner", "items", "missing"]
    assert d["values"] == [1.0, 2.0] and isinstance(d["values"], list)
    assert d["limits"] == [0.1, 0.9]
    assert d["inner"] == {"x": 3.0}
    assert d["items"] == [{"x": 1.0}, {"x": 2.0}]
    assert math.isnan(d["missing"])  # NaN stays (to_jsonable makes it null)


def test_skip_and_extra():
    o = _Outer("a", np.zeros(1), (0.0, 1.0), _Inner(0.0), ())
    d = fields_dict(o, skip=("values", "items"), name="b", n=2)
    # a replaced field keeps its place, a new one follows
    assert list(d) == ["name", "limits", "inner", "missing", "n"]
    assert d["name"] == "b" and d["n"] == 2
