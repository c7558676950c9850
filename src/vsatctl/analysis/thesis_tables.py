"""The thesis's design tables recomputed: every printed cell beside the computed value.

Tables 4-1, 4-2, 4-3 (PI on the actuator model), 5-1, 5-2 (PI + notch on the flexible model),
5-3 (PID with and without the low-pass), eqs 5.6-5.9, 5.11-5.12, the lead compensator of 4.1 and
the Appendix-B gains, plus the re-derived reference values of SPEC 8.  A cell *matches* when
the computed value rounds to the printed one (tolerance: half a unit of the last printed
digit, unless the cell says otherwise); a cell that does not match says why.

Findings (each is a cell note as well):

* The rows printed as "Kp 2.4, Ki 5" in Tables 4-1, 4-2 and 4-3 were computed with Kp = 2.45
  (the gain in the legends of Figs 4.14 and 4.18): every one of their cells matches Kp 2.45.
* Table 4-3 is reproduced by sampling the *continuous closed loop* with zoh (z = e^{sT}, what
  MATLAB's ``c2d(feedback(C*G, 1), T)`` does), not by discretising plant and controller
  separately (see :func:`table_4_3_discretisation_search`); the firmware's backward Euler
  (eq. 4.11-4.12) gives z1 about 0.01 larger.
* Table 5-2's second row, labelled filter poles -16, holds the eigenvalues for poles at -30
  (the case of Table 5-1).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from .._lazy import control
from ..control import ControllerSpec, build_controller
from ..control.pid import METHODS
from ..profile import Profile, load_profile
from .discrete import discretize_tf
from .filter_design import design_lowpass, design_notch, pid_from_zeros
from .locus import breakaway_points
from .lti import LoopAnalysis, analyze_loop
from .resolve import resolve_plant
from .transfer import _quiet, _sorted_roots, tf_coefficients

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
        return {
            "key": self.key,
            "title": self.title,
            "source": self.source,
            "setup": self.setup,
            "cells": [c.to_dict() for c in self.cells],
            "notes": list(self.notes),
            "n_cells": self.n_cells,
            "n_match": self.n_match,
        }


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


def _spec8(ctx: _Ctx) -> ThesisTable:
    printed = {
        (5.0, 25.0): ("-12.9", "-3.56 ± j6.75", "44..45", "0.13"),
        (1.45, 5.0): ("-18.0", "-0.975 ± j2.71", "≈45", "0.33"),
        (1.45, 2.0): ("-17.7", "-1.13 ± j1.45", "≈28", "0.45"),
        (2.4, 5.0): ("-16.1", "-1.95 ± j2.35", "≈28", "0.27"),
    }
    cells = []
    for (kp, ki), (l1, l23, os_, tr) in printed.items():
        a = ctx.pi(kp, ki)
        case = f"Kp {kp:g}, Ki {ki:g}"
        cells += [
            ThesisCell(
                case,
                "λ1",
                l1,
                _real(a, -15),
                note="-18.05 rounds to -18.1 (the thesis prints -18)"
                if kp == 1.45 and ki == 5
                else "",
            ),
            ThesisCell(case, "λ2,3", l23, _pair(a)),
            ThesisCell(
                case, "%OS", os_, a.step.overshoot_pct, "%", tolerance=None if ".." in os_ else 1.0
            ),
            ThesisCell(case, "Tr (10-90 %)", tr, a.step.rise_time_s, "s", tolerance=0.01),
        ]
    return ThesisTable(
        "spec_8",
        "SPEC 8: PI on the actuator model (re-derived reference values)",
        "SPEC 8 table (c = 1.5, a = 20)",
        "plant 30/(s (s + 20)), PI Kp + Ki/s, unity feedback, continuous, no delay",
        tuple(cells),
        ("SPEC 8 quotes %OS and Tr as approximate ('≈'): tolerance 1 point and 0.01 s.",),
    )


def _table_4_1(ctx: _Ctx) -> ThesisTable:
    printed = {
        (5.0, 25.0): ("-5", "45", "1.1", "0.128"),
        (1.45, 5.0): ("-3.45", "45", "3.75", "0.33"),
        (1.45, 2.0): ("-1.4", "28", "3.77", "0.459"),
        (2.4, 5.0): ("-2", "28", "1.6", "0.273"),
    }
    os_note = (
        "printed to whole percent but 0.7-0.9 points from the exact response (not rounding); "
        "no delay or discretisation variant reproduces all rows"
    )
    cells = []
    for (kp, ki), (a1, os_, ts, tr) in printed.items():
        a = ctx.pi(kp, ki)
        case = f"Kp {kp:g}, Ki {ki:g}"
        note_24 = (
            "with Kp 2.4 the response is still outside the 2 % band at 1.6 s; " + KP_245
            if kp == 2.4
            else ""
        )
        cells += [
            ThesisCell(case, "zero a1", a1, -ki / kp),
            ThesisCell(
                case, "%PO", os_, a.step.overshoot_pct, "%", os_note if kp != 2.4 else KP_245
            ),
            ThesisCell(
                case,
                "Ts (2 %)",
                ts,
                a.step.settling_time_s,
                "s",
                "not reproduced (the 2 % band is left for the last time at 3.69 s on any fine grid)"
                if (kp, ki) == (1.45, 5.0)
                else note_24,
            ),
            ThesisCell(
                case, "Tr (10-90 %)", tr, a.step.rise_time_s, "s", KP_245 if kp == 2.4 else ""
            ),
        ]
    a = ctx.pi(2.45, 5.0)
    case = "Kp 2.45, Ki 5"
    cells += [
        ThesisCell(case, "zero a1", "-2", -5 / 2.45, note=KP_245),
        ThesisCell(case, "%PO", "28", a.step.overshoot_pct, "%", KP_245),
        ThesisCell(case, "Ts (2 %)", "1.6", a.step.settling_time_s, "s", KP_245),
        ThesisCell(case, "Tr (10-90 %)", "0.273", a.step.rise_time_s, "s", KP_245),
    ]
    return ThesisTable(
        "table_4_1",
        "Table 4-1: step response characteristics of the PI compensated system",
        "thesis 4.2.3, Table 4-1, Fig. 4.14",
        "actuator plant 30/(s (s + 20)), PI, unity feedback, continuous, no Pade delay "
        "(the thesis: 'simulations are done without the second order Pade approximation')",
        tuple(cells),
        (
            "Step metrics: python-control step_info on a fine grid (rise refined on its own "
            "window); settling band 2 %, rise 10-90 %.",
            "%PO of the exact continuous responses: 44.1, 45.8, 27.3 against the printed 45, 45, "
            "28; SPEC 8 quotes them as ≈ 44-45, ≈ 45, ≈ 28.  A Pade-2 delay gives 50.8, 48.1, "
            "28.2: the printed figures are not the delayed loop either.",
            "The row labelled Kp 2.4 is the response for Kp 2.45: Ts 1.61 s and Tr 0.273 s match "
            "Kp 2.45, while Kp 2.4 gives Ts 2.23 s, Tr 0.275 s.",
        ),
    )


def _table_4_2(ctx: _Ctx) -> ThesisTable:
    printed = {
        (5.0, 25.0): ("-12.9", "-3.56 ± j6.75", "0.078", "0.28", "62.2", "0.467"),
        (1.45, 5.0): ("-18", "-0.975 ± j2.71", "0.056", "1.03", "70.2", "0.338"),
        (1.45, 2.0): ("-17.7", "-1.13 ± j1.45", "0.056", "0.88", "52.1", "0.615"),
        (2.4, 5.0): ("-16", "-2 ± j2.32", "0.063", "0.5", "49.2", "0.655"),
    }
    cells = []
    rows = list(printed.items()) + [((2.45, 5.0), printed[(2.4, 5.0)])]
    for (kp, ki), (l1, l23, t1, t23, beta, zeta) in rows:
        a = ctx.pi(kp, ki)
        case = f"Kp {kp:g}, Ki {ki:g}"
        r, c = _real(a, -15), _pair(a)
        n24 = (
            KP_245
            if kp == 2.45
            else ("not Kp 2.4: the printed row is Kp 2.45 (next rows)" if kp == 2.4 else "")
        )
        n_tau = (
            "the thesis took 1/18 from the rounded eigenvalue; 1/18.05 = 0.0554"
            if (kp, ki) == (1.45, 5.0)
            else n24
        )
        cells += [
            ThesisCell(case, "λ1", l1, r, note=n24),
            ThesisCell(case, "λ2,3", l23, c, note=n24),
            ThesisCell(case, "τλ1 = 1/|λ1|", t1, 1 / abs(r.real), "s", n_tau),
            ThesisCell(case, "τλ2,3 = 1/|Re|", t23, 1 / abs(c.real), "s", n24),
            ThesisCell(
                case,
                "β = atan(Im/-Re)",
                beta,
                _beta(c),
                "deg",
                "49.2° is atan(2.32/2) of the rounded eigenvalue; the exact pair gives 49.11°"
                if kp == 2.45
                else n24,
            ),
            ThesisCell(case, "ζ = cos β", zeta, _zeta(c), "", n24),
        ]
    return ThesisTable(
        "table_4_2",
        "Table 4-2: closed-loop characteristics of PI control",
        "thesis 4.2.3, Table 4-2, Fig. 4.19",
        "actuator plant 30/(s (s + 20)), PI, unity feedback: eigenvalues of the closed loop, "
        "time constants 1/|Re|, beta = atan(|Im| / -Re), zeta = cos beta",
        tuple(cells),
        (
            "The printed row 'Kp 2.4, Ki 5' (λ1 = -16, -2 ± j2.32, 0.063, 0.5, 49.2°, 0.655) is "
            "the closed loop for Kp 2.45; Kp 2.4 gives -16.11, -1.946 ± j2.351 (as SPEC 8).",
        ),
    )


def _table_4_3(ctx: _Ctx) -> ThesisTable:
    printed = {
        (5.0, 25.0): ("0.8792", "0.9628 ± j0.0651"),
        (1.45, 5.0): ("0.8348", "0.9899 ± j0.0269"),
        (1.45, 2.0): ("0.8375", "0.9887 ± j0.0143"),
        (2.4, 5.0): ("0.8522", "0.9799 ± j0.0227"),
    }
    cells = []
    rows = list(printed.items()) + [((2.45, 5.0), printed[(2.4, 5.0)])]
    for (kp, ki), (z1, z23) in rows:
        a = ctx.pi(kp, ki)
        with _quiet():
            zp = _sorted_roots(control.poles(control.sample_system(a.closed_loop, ctx.dt, "zoh")))
        case = f"Kp {kp:g}, Ki {ki:g}"
        note = KP_245 if kp == 2.45 else ("the printed row is Kp 2.45" if kp == 2.4 else "")
        real = min((p for p in zp if p.imag == 0), key=lambda p: abs(p - float(z1)))
        cells += [
            ThesisCell(case, "z1", z1, real, note=note),
            ThesisCell(case, "z2,3", z23, _nearest(zp, parse_printed(z23)[1]), note=note),
        ]
    search = table_4_3_discretisation_search(ctx.profile)
    best = search.rows[0]
    fw = next(r for r in search.rows if r.plant_method == r.controller_method == "backward_euler")
    sep = [r for r in search.rows if r.plant_method != "closed loop"]
    return ThesisTable(
        "table_4_3",
        "Table 4-3: poles of the closed-loop pulse transfer function (T = 0.01 s)",
        "thesis 4.2.3, Table 4-3, eq. 4.12",
        "the continuous PI closed loop sampled with zoh: z = e^{sT} of its eigenvalues "
        "(MATLAB c2d(feedback(C*G,1), T))",
        tuple(cells),
        (
            f"Discretisation that reproduces Table 4-3: {best.label} (max |Δz| = "
            f"{best.max_abs_difference:.1e} over the four rows, all at the printed 4 decimals).",
            f"Plant and controller discretised separately do not: best {sep[0].label} (max |Δz| "
            f"{sep[0].max_abs_difference:.1e}); the firmware's backward Euler for both (eq. "
            f"4.11-4.12) gives max |Δz| {fw.max_abs_difference:.4f} (z1 about 0.01 larger).",
            "Eq. 4.12 as extracted prints the z^2 coefficient as (3 + aT + caKpT^2)/a2; the "
            "backward-Euler product gives (3 + 2aT + caKpT^2)/a2.",
        ),
    )


@dataclass(frozen=True)
class DiscretisationRow:
    plant_method: str
    controller_method: str
    max_abs_difference: float
    n_match: int  # of the 8 printed pole values, how many round to the printed 4 decimals

    @property
    def label(self) -> str:
        if self.plant_method == "closed loop":
            return "the continuous closed loop sampled with zoh (z = e^{sT})"
        return f"plant {self.plant_method} + controller {self.controller_method}"

    def to_dict(self) -> dict:
        return {**self.__dict__, "label": self.label}


@dataclass(frozen=True)
class DiscretisationSearch:
    """Which discretisation reproduces thesis Table 4-3 (rows Kp/Ki 5/25, 1.45/5, 1.45/2 and
    2.45/5, the gain the thesis actually used for its '2.4' row)."""

    rows: tuple[DiscretisationRow, ...]  # best first

    @property
    def best(self) -> DiscretisationRow:
        return self.rows[0]

    def to_dict(self) -> dict:
        return {"rows": [r.to_dict() for r in self.rows], "best": self.best.label}


def table_4_3_discretisation_search(profile: Profile | None = None) -> DiscretisationSearch:
    """Try every plant method x controller method (and the closed loop sampled as a whole)
    against the printed poles of Table 4-3."""
    prof = profile or load_profile()
    dt = prof.controller.period_s
    printed = {
        (5.0, 25.0): (0.8792, 0.9628 + 0.0651j),
        (1.45, 5.0): (0.8348, 0.9899 + 0.0269j),
        (1.45, 2.0): (0.8375, 0.9887 + 0.0143j),
        (2.45, 5.0): (0.8522, 0.9799 + 0.0227j),
    }
    g = resolve_plant("actuator", prof).tf

    def score(poles_for) -> tuple[float, int]:
        worst, n = 0.0, 0
        for (kp, ki), (z1, z2) in printed.items():
            p = poles_for(kp, ki)
            reals = [q for q in p if abs(q.imag) < 1e-9]
            for target, cands in ((z1, reals), (z2, [q for q in p if q.imag > 0])):
                if not cands:
                    worst = math.inf
                    continue
                q = min(cands, key=lambda c: abs(c - target))
                d = abs(q - target)
                worst = max(worst, d)
                n += int(
                    abs(round(q.real, 4) - complex(target).real) < 1e-9
                    and abs(round(abs(q.imag), 4) - complex(target).imag) < 1e-9
                )
        return worst, n

    def c_tf(kp, ki):
        return build_controller(ControllerSpec("pi", kp=kp, ki=ki), dt).continuous_tf()

    gz = {m: discretize_tf(g, dt, m) for m in METHODS}
    cz = {(kp, ki, m): discretize_tf(c_tf(kp, ki), dt, m) for kp, ki in printed for m in METHODS}
    rows = []
    for pm in METHODS:
        for cm in METHODS:

            def poles(kp, ki, pm=pm, cm=cm):
                with _quiet():
                    cl = control.feedback(cz[(kp, ki, cm)] * gz[pm], 1)
                    return _sorted_roots(control.poles(cl))

            w, n = score(poles)
            rows.append(DiscretisationRow(pm, cm, w, n))

    def sampled(kp, ki):
        with _quiet():
            cl = control.feedback(c_tf(kp, ki) * g, 1)
            return _sorted_roots(control.poles(control.sample_system(cl, dt, "zoh")))

    w, n = score(sampled)
    rows.append(DiscretisationRow("closed loop", "zoh", w, n))
    rows.sort(key=lambda r: (-r.n_match, r.max_abs_difference))
    return DiscretisationSearch(tuple(rows))


def _lead(ctx: _Ctx) -> ThesisTable:
    a = ctx.loop("actuator", ControllerSpec("lead"))
    num, den = tf_coefficients(a.open_loop)
    ol_pole = min((p for p in np.roots(den) if abs(p) > 1e-9), key=abs)
    lead = build_controller(ControllerSpec("lead"), ctx.dt)
    u0 = lead.step(3000.0)
    g = resolve_plant("actuator", ctx.profile).tf
    brk = breakaway_points(g)
    cells = (
        ThesisCell("P (uncompensated)", "root-locus break-away point", "-10", brk[0].real),
        ThesisCell("lead 300 (s+20)/(s+300)", "open-loop gain 9000/(s(s+300))", "9000", num[-1]),
        ThesisCell("lead 300 (s+20)/(s+300)", "open-loop pole after cancellation", "-300", ol_pole),
        ThesisCell(
            "lead 300 (s+20)/(s+300)",
            "cancelled pole (pole-zero cancellation)",
            "-20",
            a.cancelled_poles[0] if a.cancelled_poles else math.nan,
        ),
        ThesisCell("lead 300 (s+20)/(s+300)", "λ1", "-33.81", _real(a, -33)),
        ThesisCell("lead 300 (s+20)/(s+300)", "λ2", "-266.2", _real(a, -266)),
        ThesisCell(
            "lead, 3000-BITS step",
            "calculated control input",
            "≈300000",
            u0,
            "bits",
            "first sample of the firmware's backward-Euler lead, K (1 + zT)/(1 + pT) x 3000; "
            "the continuous lead asks K x 3000 = 900 000 at t = 0+; printed to 1 significant "
            "figure (tolerance 50 000)",
            tolerance=50_000.0,
        ),
    )
    return ThesisTable(
        "lead",
        "Pre-existing controller: lead filter (eq. 4.1-4.2, Figs 4.1, 4.4, 4.6)",
        "thesis 4.1; SPEC 6",
        "actuator plant 30/(s (s + 20)), lead K (s + z)/(s + p) with K 300, z 20, p 300",
        cells,
        (
            "The lead's zero cancels the plant pole at -20 exactly: open loop 9000/(s (s + 300)); "
            "the cancelled mode remains an internal (unobservable from the reference) mode.",
        ),
    )


def _all_modes(a: LoopAnalysis) -> list[complex]:
    """Closed-loop eigenvalues including exactly cancelled modes (the thesis lists them)."""
    return [e.value for e in a.eigenvalues] + [complex(c) for c in a.cancelled_poles]


THESIS_FORM = (
    "the thesis's factorised form of eq. 5.2: 30 (s^2 + 2 ζa ωna s + ωna^2)/(s (s + 20) "
    "(s^2 + 2 ζ ωna s + ωna^2)), zeros at ζa 0.0133, poles at ζ"
)


def _flexible(ctx: _Ctx) -> ThesisTable:
    za = ctx.profile.antenna.feedhorn_zeta
    model_a = ctx.loop("flexible", ControllerSpec("p", kp=1.0), za)
    model_5 = ctx.loop("flexible", ControllerSpec("p", kp=1.0), 0.05)
    form_a = ctx.loop("flexible-thesis", ControllerSpec("p", kp=1.0), za)
    form_5 = ctx.loop("flexible-thesis", ControllerSpec("p", kp=1.0), 0.05)
    num, den = tf_coefficients(model_a.plant.tf)
    printed_tf = control.tf([30, 12.77, 7680], [1, 20, 264.3, 5011, 0])
    with _quiet():
        pr_cl = list(_sorted_roots(control.poles(control.feedback(printed_tf, 1))))
    den_note = (
        "the printed cubic factors as (s + 19.575)(s^2 + 0.425 s + 256); the mass-spring-damper "
        "model gives s^3 + 20.43 s^2 + 265.4 s + 5120, the eq. 5.2 form (s + 20)(s^2 + 0.4256 s "
        "+ 256) = s^3 + 20.43 s^2 + 264.5 s + 5120"
    )
    cells = [
        ThesisCell("eq. 5.6 (model, ζa 0.0133)", "numerator s^2", "30", num[-3]),
        ThesisCell("eq. 5.6 (model, ζa 0.0133)", "numerator s", "12.77", num[-2]),
        ThesisCell("eq. 5.6 (model, ζa 0.0133)", "numerator 1", "7680", num[-1]),
        ThesisCell(
            "eq. 5.6 (model, ζa 0.0133)", "denominator s^2 (cubic)", "20", den[1], note=den_note
        ),
        ThesisCell(
            "eq. 5.6 (model, ζa 0.0133)", "denominator s (cubic)", "264.3", den[2], note=den_note
        ),
        ThesisCell(
            "eq. 5.6 (model, ζa 0.0133)", "denominator 1 (cubic)", "5011", den[3], note=den_note
        ),
    ]
    for case, a_or_poles, note in (
        ("eq. 5.7, eq. 5.2 form, ζ = ζa", form_a, ""),
        (
            "eq. 5.7, mass-spring-damper model, ζa",
            model_a,
            "the model's feedhorn pair does not cancel exactly: -18.34 (the eq. 5.2 form: -18.37)",
        ),
        ("eq. 5.7 from the printed eq. 5.6", pr_cl, "the printed eq. 5.6 does not give eq. 5.7"),
    ):
        poles = a_or_poles if isinstance(a_or_poles, list) else _all_modes(a_or_poles)
        cells += [
            ThesisCell(case, "closed-loop pole", "-1.6", _nearest(poles, -1.6), note=note),
            ThesisCell(case, "closed-loop pole", "-18.4", _nearest(poles, -18.4), note=note),
            ThesisCell(case, "closed-loop pair", "-0.2 ± j16", _nearest(poles, -0.2 + 16j)),
        ]
        if not isinstance(a_or_poles, list):
            zs = list(a_or_poles.zeros) + [complex(c) for c in a_or_poles.cancelled_poles]
            cells.append(
                ThesisCell(case, "closed-loop zeros", "-0.2 ± j16", _nearest(zs, -0.2 + 16j))
            )
    n184 = "eq. 5.8 repeats the real factors of eq. 5.7; with ζ 0.05 they move to -1.65, -18.30"
    for case, a, znote in (
        ("eq. 5.8, eq. 5.2 form, ζ 0.05", form_5, ""),
        (
            "eq. 5.8, mass-spring-damper model, ζ 0.05",
            model_5,
            "in the mass-spring-damper model ζ is the damper Ba = 2 ζ ωna Ma, which moves the "
            "zeros with the poles; the thesis changed only the poles",
        ),
    ):
        poles = _all_modes(a)
        cells += [
            ThesisCell(case, "closed-loop pole", "-1.6", _nearest(poles, -1.6)),
            ThesisCell(case, "closed-loop pole", "-18.4", _nearest(poles, -18.4), note=n184),
            ThesisCell(
                case,
                "closed-loop pair",
                "-0.83 ± j16",
                _nearest(poles, -0.83 + 16j),
                note=znote and "the model's closed-loop pair is at ζ 0.051: -0.816 ± j15.99",
            ),
            ThesisCell(
                case, "closed-loop zeros", "-0.2 ± j16", _nearest(a.zeros, -0.2 + 16j), note=znote
            ),
        ]
    return ThesisTable(
        "eq_5_6_5_8",
        "Eqs 5.6-5.8: flexible feedhorn model, open and unity-feedback closed loop",
        "thesis 5.1.1-5.1.2, eqs 5.1, 5.2, 5.6, 5.7, 5.8; SPEC 5.4",
        "P = 1 unity feedback on (a) " + THESIS_FORM + " = ζa (5.7) or 0.05 (5.8), and (b) the "
        "mass-spring-damper model of SPEC 5.4 (plant 'flexible')",
        tuple(cells),
        (
            "Eq. 5.7 (poles and zeros) is reproduced by the eq. 5.2 form with ζ = ζa, where the "
            "feedhorn pair cancels exactly (the closed loop is then the actuator's "
            "30/(s^2 + 20 s + 30) = (s + 1.63)(s + 18.37)).",
            "Eq. 5.6 as printed is consistent with neither: " + den_note + ".",
        ),
    )


def _pi_notch_spec(n: float) -> ControllerSpec:
    return ControllerSpec("pi-notch", kp=2.5, ki=4.0, notch=(16.0, 0.05), notch_poles=(n, n))


_MODEL_NOTE = (
    "mass-spring-damper model (SPEC 5.4): its zeros move with ζ, so the notch does not cancel "
    "the feedhorn poles exactly"
)


def _table_5_1(ctx: _Ctx) -> ThesisTable:
    printed = {20.0: ("0.399", "3.24", "44.3", "0.5"), 30.0: ("0.675", "7.67", "46", "0.3")}
    cells = []
    for plant, tag, note in (
        ("flexible-thesis", "eq. 5.2 form", ""),
        ("flexible", "mass-spring-damper", _MODEL_NOTE),
    ):
        for n, (tr, ts, os_, zeta) in printed.items():
            a = ctx.loop(plant, _pi_notch_spec(n))
            case = f"{tag}, filter poles -{n:g}"
            cells += [
                ThesisCell(case, "Tr (10-90 %)", tr, a.step.rise_time_s, "s", note),
                ThesisCell(case, "Ts (2 %)", ts, a.step.settling_time_s, "s", note),
                ThesisCell(case, "%PO", os_, a.step.overshoot_pct, "%", note),
                ThesisCell(
                    case, "ζ of the dominant pair", zeta, _zeta(_dominant_pair(a)), note=note
                ),
            ]
    return ThesisTable(
        "table_5_1",
        "Table 5-1: step response of the PI-notch compensated system",
        "thesis 5.1.2, Table 5-1, Figs 5.10-5.12",
        "PI Kp 2.5 Ki 4 with a notch ωn 16, ζ 0.05, poles n1 = n2 = 20 or 30, unity feedback, "
        "on " + THESIS_FORM + " 0.05 (thesis), and on the mass-spring-damper model",
        tuple(cells),
        (
            "The eq. 5.2 form with poles at ζ 0.05 (cancelled exactly by the notch's zeros) "
            "reproduces every cell; the mass-spring-damper model is within 1 % in time and 1 "
            "point in %PO.",
            "Dominant pair: the complex closed-loop pair of smallest natural frequency.",
        ),
    )


def _table_5_2(ctx: _Ctx) -> ThesisTable:
    printed20 = ("-25.7 ± j12.2", "-0.8 ± j16", "-1.2 ± j2.1", "-6.2")
    printed16 = ("-33.1 ± j12.3", "-0.8 ± j16", "-0.5 ± j1.3", "-12.8")
    names = ("λ1,2", "λ3,4", "λ5,6", "λ7")
    cells = []
    for plant, n, printed, label, note in (
        ("flexible-thesis", 20.0, printed20, "eq. 5.2 form, filter poles -20", ""),
        (
            "flexible-thesis",
            16.0,
            printed16,
            "eq. 5.2 form, filter poles -16 (as labelled)",
            "the row labelled -16 holds the eigenvalues for poles at -30",
        ),
        ("flexible-thesis", 30.0, printed16, "eq. 5.2 form, poles -30 (values printed as -16)", ""),
        ("flexible", 20.0, printed20, "mass-spring-damper, filter poles -20", _MODEL_NOTE),
        (
            "flexible",
            30.0,
            printed16,
            "mass-spring-damper, poles -30 (printed as -16)",
            _MODEL_NOTE,
        ),
    ):
        a = ctx.loop(plant, _pi_notch_spec(n))
        poles = _all_modes(a)
        for q, text in zip(names, printed, strict=True):
            target = parse_printed(text)[1]
            cells.append(ThesisCell(label, q, text, _nearest(poles, complex(target)), note=note))
    return ThesisTable(
        "table_5_2",
        "Table 5-2: eigenvalues of the PI-notch compensated system (Kp 2.5, Ki 4)",
        "thesis 5.1.2, Table 5-2",
        "PI Kp 2.5 Ki 4, notch ωn 16 ζ 0.05, poles n1 = n2, unity feedback, on "
        + THESIS_FORM
        + " 0.05; 7 eigenvalues including the cancelled feedhorn pair -0.8 ± j15.98",
        tuple(cells),
        (
            "The second printed row, labelled filter poles -16, is the case of poles at -30 "
            "(Table 5-1's second case): it matches -30 at the printed rounding; poles at -16 "
            "give -22.8 ± j11.8, -1.62 ± j3.81, -2.72.",
        ),
    )


def _filters(ctx: _Ctx) -> ThesisTable:
    dt = ctx.dt
    nf = design_notch(16.0, 0.05, 20.0, 20.0, dt)
    lp = design_lowpass(82.0, 0.7, dt)
    cells = []
    for src, vals in (
        ("eq. 5.9 (thesis, rounded)", ("0.7", "-1.4", "0.7", "1.7", "-0.7")),
        ("SPEC 6", ("0.7233", "-1.4", "0.6944", "1.6667", "-0.6944")),
    ):
        comp = (nf.b[0], nf.b[1], nf.b[2], -nf.a[1], -nf.a[2])
        for q, text, c in zip(
            ("r(k)", "r(k-1)", "r(k-2)", "y(k-1)", "y(k-2)"), vals, comp, strict=True
        ):
            cells.append(ThesisCell(f"notch, {src}", f"coefficient of {q}", text, c))
    db = 20 * math.log10(nf.dc_gain)
    dc_note = (
        f"The notch's DC gain is ωn^2/(n1 n2) = {nf.dc_gain:.2f} ({db:.1f} dB): it lowers the "
        "low-frequency loop gain -- the 'dc gain offset' the thesis suspects in 5.1.2."
    )
    cn, cd = lp.continuous_num, lp.continuous_den
    cells += [
        ThesisCell("low-pass, eq. 5.11", "numerator ωc^2", "6724", cn[-1]),
        ThesisCell("low-pass, eq. 5.11", "denominator s (2 ζ ωc)", "114.8", cd[1]),
        ThesisCell("low-pass, eq. 5.11", "denominator 1 (ωc^2)", "6724", cd[2]),
    ]
    for src, vals in (
        ("eq. 5.12 (thesis, rounded)", ("0.24", "1.1", "-0.35")),
        ("SPEC 6", ("0.2384", "1.1162", "-0.3546")),
    ):
        comp = (lp.b[0], -lp.a[1], -lp.a[2])
        for q, text, c in zip(("r(k)", "y(k-1)", "y(k-2)"), vals, comp, strict=True):
            cells.append(ThesisCell(f"low-pass, {src}", f"coefficient of {q}", text, c))
    return ThesisTable(
        "filters",
        "Eqs 5.9, 5.11, 5.12: notch and low-pass difference equations (backward Euler, T 0.01 s)",
        "thesis 5.1.1-5.1.2 (eqs 5.3-5.5, 5.9), 5.2.1 (eqs 5.10-5.13); SPEC 6",
        "notch ωn 16 rad/s, ζ 0.05, n1 = n2 = 20; low-pass ωc 82 rad/s, ζ 0.7; "
        "y(k) = Σ b r(k-i) - Σ a y(k-i)",
        tuple(cells),
        (
            "Eq. 5.9 prints the notch to one decimal (0.7/1.4/0.7/1.7/0.7), eq. 5.12 to two.",
            "python-control cross-check: sample_system(G(s), T, 'backward_diff') gives the same "
            "coefficients (test_filter_design).",
            dc_note,
        ),
    )


def _table_5_3(ctx: _Ctx) -> ThesisTable:
    base = {"kp": 2.0, "ki": 3.0, "kd": 0.25}
    with_lpf = ctx.loop("actuator", ControllerSpec("pid-lpf", lpf=(82.0, 0.7), **base))
    without = ctx.loop("actuator", ControllerSpec("pid", **base))
    lp_note = (
        "not reproduced with ωc 82, ζ 0.7 (eq. 5.11): ζ_LP ≈ 0.705 would give -51.5 ± j54.9, -30.3"
    )
    step_note = (
        "not reproduced by one model: the printed eq. 5.6 plant comes closer here (0.446 s, "
        "2.44 s, 19.5 %) but then misses the row without the filter (0.465 s, 2.43 s, 19.8 %)"
    )
    cells = []
    for case, a, vals, note in (
        ("with low-pass", with_lpf, ("0.447", "2.45", "19.5"), step_note),
        ("without low-pass", without, ("0.472", "2.46", "20"), ""),
    ):
        cells += [
            ThesisCell(case, "Tr (10-90 %)", vals[0], a.step.rise_time_s, "s", note),
            ThesisCell(case, "Ts (2 %)", vals[1], a.step.settling_time_s, "s", note),
            ThesisCell(case, "%PO", vals[2], a.step.overshoot_pct, "%", note),
        ]
    pw = [e.value for e in with_lpf.eigenvalues]
    po = [e.value for e in without.eigenvalues]
    cells += [
        ThesisCell(
            "with low-pass", "λ1,2", "-51.5 ± j54.5", _nearest(pw, -51.5 + 54.5j), note=lp_note
        ),
        ThesisCell("with low-pass", "λ3,4", "-1.1 ± j1.5", _nearest(pw, -1.1 + 1.5j)),
        ThesisCell("with low-pass", "λ5", "-30.4", _nearest(pw, -30.4), note=lp_note),
        ThesisCell("without low-pass", "λ1,2", "-1.1 ± j1.52", _nearest(po, -1.1 + 1.52j)),
        ThesisCell(
            "without low-pass",
            "λ5",
            "-25.2",
            _nearest(po, -25.2),
            note="-25.27 truncated rather than rounded (the flexible plant gives -25.24)",
        ),
    ]
    return ThesisTable(
        "table_5_3",
        "Table 5-3: PID (Kp 2, Ki 3, Kd 0.25) with and without the low-pass on the derivative",
        "thesis 5.2.2, Table 5-3, eq. 5.14, Fig. 5.23",
        "actuator plant 30/(s (s + 20)); Kp + Kd s ωc^2/(s^2 + 2 ζ ωc s + ωc^2) + Ki/s, "
        "ωc 82 rad/s, ζ 0.7, unity feedback",
        tuple(cells),
        (
            "The low-pass's fast pair and real pole differ from the printed ones by about 1-2 %;"
            " the dominant pair and the step metrics agree within a few thousandths.",
        ),
    )


def _appendix_b(ctx: _Ctx) -> ThesisTable:
    cells = []
    for z1, z2, kp, ki in ((5, 25, "30", "125"), (25, 35, "60", "875"), (2, 3, "5", "6")):
        g = pid_from_zeros(z1, z2, 1.0)
        case = f"zeros -{z1}, -{z2}, Kd 1"
        cells += [ThesisCell(case, "Kp", kp, g.kp), ThesisCell(case, "Ki", ki, g.ki)]
    a = ctx.loop("actuator", ControllerSpec("pid", kp=30.0, ki=125.0, kd=1.0))
    cells += [
        ThesisCell("zeros -5, -25, Kd 1", "Tr (10-90 %)", "<0.1", a.step.rise_time_s, "s"),
        ThesisCell(
            "zeros -5, -25, Kd 1",
            "Ts (2 %)",
            "0.6",
            a.step.settling_time_s,
            "s",
            "the thesis reads 0.6 s off Fig. A2.1 (whose axis ends at 0.6 s); the 2 % settling "
            "time of the continuous loop is 0.39 s",
            tolerance=0.05,
        ),
    ]
    return ThesisTable(
        "appendix_b",
        "Appendix B: PID gains from two zeros (Kp = Kd (ac1 + ac2), Ki = Kd ac1 ac2)",
        "thesis Appendix B, eq. A2.1, Figs A2.1-A2.6",
        "PID Kd (s + ac1)(s + ac2)/s on the actuator plant 30/(s (s + 20))",
        tuple(cells),
    )


def thesis_tables(profile: Profile | None = None) -> list[ThesisTable]:
    """Every reproduced thesis table, in the thesis's order (SPEC 8 first): each printed value
    beside the one computed now, with its tolerance.

    Parameters
    ----------
    profile : Profile, optional
        The antenna profile (default: the built-in SF1200, whose values the thesis printed).

    Returns
    -------
    list of ThesisTable
        One per table (``key``, ``title``, ``source``, ``cells``; ``n_match`` of ``n_cells``
        cells agree).
    """
    ctx = _Ctx(profile or load_profile())
    return [
        _spec8(ctx),
        _lead(ctx),
        _table_4_1(ctx),
        _table_4_2(ctx),
        _table_4_3(ctx),
        _flexible(ctx),
        _table_5_1(ctx),
        _table_5_2(ctx),
        _filters(ctx),
        _table_5_3(ctx),
        _appendix_b(ctx),
    ]


def thesis_summary(tables: list[ThesisTable]) -> dict:
    n = sum(t.n_cells for t in tables)
    m = sum(t.n_match for t in tables)
    return {
        "tables": len(tables),
        "cells": n,
        "matched": m,
        "differ": n - m,
        "differing_cells": [
            {"table": t.key, "case": c.case, "quantity": c.quantity, "note": c.note}
            for t in tables
            for c in t.mismatches
        ],
    }
