"""Report sections: the profile and the linkage kinematics."""

from __future__ import annotations

import numpy as np

from ..figures import kinematics as kfig
from ..kinematics import mobility, sweep
from .context import ReportContext
from .model import Figure, Section, Table


def profile_section(ctx: ReportContext) -> Section:
    p = ctx.profile
    rows = []
    for section, fields in p.to_dict().items():
        for k, v in fields.items():
            rows.append([section, k, f"{v:g}" if isinstance(v, float) else str(v)])
    return Section(
        "profile",
        f"Profile {p.name}",
        [
            f"{p.meta.description}.",
            "Every value below is the validated profile the whole study uses; units are in the "
            "field names. Copy it with <code>vsatctl profile export</code> to study another antenna.",
        ],
        tables=[Table("Profile parameters", ["section", "field", "value"], rows)],
        data={"name": p.name},
    )


def _span(lo_hi, spec: str) -> str:
    """A range of the linkage summary, ``lo .. hi``, both ends formatted by ``spec``."""
    lo, hi = lo_hi
    return f"{lo:{spec}} .. {hi:{spec}}"


def kinematics_section(ctx: ReportContext) -> Section:
    lk = ctx.linkage
    mech = sweep(lk, step_deg=0.25, limits="mechanical")
    oper = sweep(lk, step_deg=0.25, limits="operating")
    lo, hi = lk.operating_range_deg
    s_lo, s_hi = lk.operating_stroke_range_m
    mu = oper.transmission_deg
    figs = [
        Figure(
            "kin_elevation_vs_stroke",
            "Elevation vs actuator stroke with the best-fit line "
            "and the operating limits (thesis Fig. 2.11).",
            kfig.plot_elevation_vs_stroke(mech, lk)[0],
        ),
        Figure(
            "kin_transmission",
            "Transmission angle vs elevation (thesis Fig. 2.12).",
            kfig.plot_transmission(mech, lk)[0],
        ),
        Figure(
            "kin_joint_rates",
            "Joint rates at a constant 0.01 m/s stroke rate over the "
            "operating range (thesis Fig. 2.14).",
            kfig.plot_joint_rates(oper)[0],
        ),
        Figure(
            "kin_endpoint_speed",
            "End-point velocity at R = 1 m (thesis Fig. 2.15).",
            kfig.plot_endpoint_speed(oper)[0],
        ),
        Figure(
            "kin_endpoint_direction",
            "Direction of the end-point velocity (thesis Fig. 2.16).",
            kfig.plot_endpoint_direction(oper)[0],
        ),
    ]
    rate = oper.crank_rate_deg_s
    bits = lk.units.stroke_to_bits
    rows = [
        ["operating range", _span((lo, hi), "g"), "deg"],
        ["operating stroke", _span((s_lo, s_hi), ".4f"), "m"],
        ["operating BITS", _span((bits(s_lo), bits(s_hi)), ".0f"), "BITS"],
        ["mechanical range (to lock less margin)", _span(lk.mechanical_range_deg, ".2f"), "deg"],
        ["lock stroke (LR + LS = L0 + L1)", f"{lk.lock_stroke_m:.4f}", "m"],
        ["full stroke passes the lock by", f"{-lk.lock_margin_m * 1000:.1f}", "mm"],
        [
            "margin from the top of the operating range to the lock",
            f"{lk.lock_clearance_m * 1000:.1f}",
            "mm",
        ],
        [
            "best-fit line",
            f"{mech.fit_slope_deg_per_m:.1f} x LS + {mech.fit_intercept_deg:.2f}",
            "deg",
        ],
        ["transmission angle over the operating range", _span((mu.min(), mu.max()), ".1f"), "deg"],
        ["elevation rate at 0.01 m/s", _span((rate.min(), rate.max()), ".2f"), "deg/s"],
        ["mobility (Gruebler)", str(mobility()), ""],
    ]
    return Section(
        "kinematics",
        "Kinematics of the elevation linkage",
        [
            f"The RPRR inverted slider-crank maps the {ctx.profile.linkage.stroke_max_m:g} m actuator "
            f"stroke to elevation; the operating range {lo:g}-{hi:g} deg uses stroke "
            f"{s_lo:.4f}-{s_hi:.4f} m.",
            f"The mechanism locks where the crank and the fixed link are collinear, at stroke "
            f"{lk.lock_stroke_m:.4f} m: the full stroke passes it by "
            f"{-lk.lock_margin_m * 1000:.1f} mm, so every command is bounded by the operating range "
            f"({lk.lock_clearance_m * 1000:.1f} mm short of the lock).",
            f"The transmission angle falls to {mu.min():.0f} deg at the top of the range, where the "
            f"elevation rate per unit stroke is highest ({rate.max() / rate.min():.1f}x the bottom).",
        ],
        tables=[Table("Linkage summary", ["quantity", "value", "unit"], rows)],
        figures=figs,
        data={
            "operating_range_deg": [lo, hi],
            "operating_stroke_range_m": [s_lo, s_hi],
            "lock_stroke_m": lk.lock_stroke_m,
            "lock_margin_m": lk.lock_margin_m,
            "fit_slope_deg_per_m": mech.fit_slope_deg_per_m,
            "fit_intercept_deg": mech.fit_intercept_deg,
            "transmission_range_deg": [float(np.min(mu)), float(np.max(mu))],
        },
    )
