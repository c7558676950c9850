"""The thesis tables' shared pieces (:mod:`.thesis_tables`): a printed cell beside its computed
value (:class:`ThesisCell`, with the printed text parsed and its rounding tolerance), a table of
cells (:class:`ThesisTable`), the analysis cache the tables share and the pole pickers they use.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from ..control import ControllerSpec
from ..jsonable import fields_dict
from ..profile import Profile
from .lti import LoopAnalysis, analyze_loop

_PM = "±"


# --- cells -------------------------------------------------------------------------------------
def _decimals(text: str) -> int:
    text = text.strip().lstrip("+-−")
    return len(text.split(".")[1]) if "." in text else 0


def _half_unit(text: str) -> float:
    return 0.5 * 10 ** (-_decimals(text))


def parse_printed(text: str) -> tuple[str, complex | float | tuple[float, float], Any]:
    """Parse a printed cell: '-3.56 ± j6.75', '0.128', '< 0.1', '44..45', '≈ 300000'.

    Returns (relation, value, tolerance) with relation one of '=', '<', '>', 'range'."""
    t = text.strip().replace("−", "-").replace(" ", "")
    rel = "="
    if t.startswith(("<", ">")):
        rel, t = t[0], t[1:]
    t = t.lstrip("≈~")
    if ".." in t:
        lo, hi = t.split("..")
        return "range", (float(lo), float(hi)), 0.0
    m = re.fullmatch(r"([-+]?[\d.]+)(?:±j([\d.]+))?", t)
    if not m:
        raise ValueError(f"cannot parse printed value {text!r}")
    re_txt, im_txt = m.group(1), m.group(2)
    if im_txt is None:
        return rel, float(re_txt), _half_unit(re_txt)
    return (
        rel,
        complex(float(re_txt), float(im_txt)),
        complex(_half_unit(re_txt), _half_unit(im_txt)),
    )


@dataclass(frozen=True)
class ThesisCell:
    """One printed value beside the computed one."""

    case: str
    quantity: str
    printed: str
    computed: float | complex
    unit: str = ""
    note: str = ""
    tolerance: float | None = None  # None: half a unit of the last printed digit
    relation: str = field(init=False)
    value: Any = field(init=False)
    tol: Any = field(init=False)

    def __post_init__(self):
        rel, val, tol = parse_printed(self.printed)
        if self.tolerance is not None:
            tol = (
                complex(self.tolerance, self.tolerance)
                if isinstance(val, complex)
                else float(self.tolerance)
            )
        c = self.computed
        if isinstance(val, complex):
            c = complex(c)
            c = complex(c.real, abs(c.imag))  # compare with the upper member of the pair
        else:
            c = float(np.real(c))
        object.__setattr__(self, "computed", c)
        object.__setattr__(self, "relation", rel)
        object.__setattr__(self, "value", val)
        object.__setattr__(self, "tol", tol)

    @property
    def difference(self) -> float | complex:
        if self.relation == "range":
            lo, hi = self.value
            return (
                0.0
                if lo <= self.computed <= hi
                else min(self.computed - lo, self.computed - hi, key=abs)
            )
        return self.computed - self.value

    @property
    def match(self) -> bool:
        c, v, eps = self.computed, self.value, 1e-9
        if self.relation == "range":
            return bool(v[0] - eps <= c <= v[1] + eps)
        if self.relation == "<":
            return bool(c < v)
        if self.relation == ">":
            return bool(c > v)
        if isinstance(v, complex):
            d = c - v
            return bool(abs(d.real) <= self.tol.real + eps and abs(d.imag) <= self.tol.imag + eps)
        if not math.isfinite(c):
            return False
        return bool(abs(c - v) <= self.tol + eps)

    def to_dict(self) -> dict:
        def enc(x):
            if isinstance(x, complex):
                return [x.real, x.imag]
            if isinstance(x, tuple):
                return list(x)
            return x

        return {
            "case": self.case,
            "quantity": self.quantity,
            "printed": self.printed,
            "printed_value": enc(self.value),
            "computed": enc(self.computed),
            "difference": enc(self.difference),
            "tolerance": enc(self.tol),
            "relation": self.relation,
            "match": self.match,
            "unit": self.unit,
            "note": self.note,
        }


@dataclass(frozen=True)
class ThesisTable:
    key: str
    title: str
    source: str
    setup: str
    cells: tuple[ThesisCell, ...]
    notes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        return (
            f"<ThesisTable {self.key}: {self.title} - {self.n_match}/{self.n_cells} cells "
            f"match ({self.source})>"
        )

    @property
    def n_cells(self) -> int:
        return len(self.cells)

    @property
    def n_match(self) -> int:
        return sum(c.match for c in self.cells)

    @property
    def mismatches(self) -> tuple[ThesisCell, ...]:
        return tuple(c for c in self.cells if not c.match)

    def to_dict(self) -> dict:
        return fields_dict(self, n_cells=self.n_cells, n_match=self.n_match)


# --- computations ------------------------------------------------------------------------------
class _Ctx:
    """Caches analyses so that the tables share them."""

    def __init__(self, profile: Profile):
        self.profile = profile
        self.dt = profile.controller.period_s

    @cache  # noqa: B019 -- one context per thesis_tables() call
    def loop(self, plant: str, spec: ControllerSpec, zeta: float | None = None) -> LoopAnalysis:
        return analyze_loop(plant, spec, profile=self.profile, dt_s=self.dt, feedhorn_zeta=zeta)

    def pi(self, kp: float, ki: float) -> LoopAnalysis:
        return self.loop("actuator", ControllerSpec("pi", kp=kp, ki=ki))


def _real(a: LoopAnalysis, near: float) -> complex:
    reals = [e.value for e in a.eigenvalues if e.is_real]
    return min(reals, key=lambda z: abs(z.real - near))


def _pair(a: LoopAnalysis, near: complex | None = None) -> complex:
    pairs = [e.value for e in a.eigenvalues if e.im > 0]
    if near is None:
        return pairs[0]
    return min(pairs, key=lambda z: abs(z - near))


def _nearest(poles, target: complex) -> complex:
    cand = [complex(p) for p in poles if complex(p).imag >= 0]
    return min(cand, key=lambda z: abs(z - target))


def _dominant_pair(a: LoopAnalysis) -> complex:
    pairs = [e for e in a.eigenvalues if e.im > 0]
    return min(pairs, key=lambda e: e.wn_rad_s).value


def _beta(z: complex) -> float:
    return math.degrees(math.atan2(abs(z.imag), -z.real))


def _zeta(z: complex) -> float:
    return -z.real / abs(z)


PI_ROWS = ((5.0, 25.0), (1.45, 5.0), (1.45, 2.0), (2.4, 5.0))
KP_245 = (
    "computed with Kp 2.45 -- the gain of the legends of Figs 4.14 and 4.18 -- the printed row "
    "labelled Kp 2.4 matches"
)
