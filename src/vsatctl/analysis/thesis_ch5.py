"""The thesis's chapter-5 tables recomputed (:mod:`.thesis_tables`): the flexible (feedhorn)
model, eqs 5.6-5.9, 5.11-5.12, PI + notch in Tables 5-1 and 5-2, the notch and low-pass filters,
and PID with and without the low-pass in Table 5-3.
"""

from __future__ import annotations

import math

from .._lazy import control
from ..control import ControllerSpec
from .filter_design import design_lowpass, design_notch
from .lti import LoopAnalysis
from .thesis_cells import (
    ThesisCell,
    ThesisTable,
    _Ctx,
    _dominant_pair,
    _nearest,
    _zeta,
    parse_printed,
)
from .transfer import _quiet, _sorted_roots, tf_coefficients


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
