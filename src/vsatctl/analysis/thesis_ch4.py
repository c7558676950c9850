"""The thesis's chapter-4 tables recomputed (:mod:`.thesis_tables`): PI on the actuator model
-- the SPEC 8 reference values, Tables 4-1, 4-2 and 4-3 (with the search over discretisations
that reproduces Table 4-3) -- and the lead compensator of 4.1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._lazy import control
from ..control import ControllerSpec, build_controller
from ..control.pid import METHODS
from ..profile import Profile, load_profile
from .discrete import discretize_tf
from .locus import breakaway_points
from .resolve import resolve_plant
from .thesis_cells import (
    KP_245,
    ThesisCell,
    ThesisTable,
    _beta,
    _Ctx,
    _nearest,
    _pair,
    _real,
    _zeta,
    parse_printed,
)
from .transfer import _quiet, _sorted_roots, tf_coefficients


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
