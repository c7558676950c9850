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

The tables are computed by chapter: :mod:`.thesis_ch4` (SPEC 8, the lead, Tables 4-1..4-3),
:mod:`.thesis_ch5` (the flexible model, Tables 5-1..5-3, the filters) and, here, Appendix B;
:mod:`.thesis_cells` holds the cell and table types.
"""

from __future__ import annotations

from ..control import ControllerSpec
from ..profile import Profile, load_profile
from .filter_design import pid_from_zeros
from .thesis_cells import ThesisCell, ThesisTable, _Ctx, parse_printed
from .thesis_ch4 import (
    DiscretisationRow,
    DiscretisationSearch,
    _lead,
    _spec8,
    _table_4_1,
    _table_4_2,
    _table_4_3,
    table_4_3_discretisation_search,
)
from .thesis_ch5 import _filters, _flexible, _table_5_1, _table_5_2, _table_5_3

__all__ = [
    "DiscretisationRow",
    "DiscretisationSearch",
    "ThesisCell",
    "ThesisTable",
    "parse_printed",
    "table_4_3_discretisation_search",
    "thesis_summary",
    "thesis_tables",
]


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
