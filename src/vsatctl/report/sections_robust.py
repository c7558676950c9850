"""Report section: Monte-Carlo robustness of every candidate against the physical specs (the
distributions and worst cases behind the verdict, which comes first in the page)."""

from __future__ import annotations

import math

from ..design.compare import PLANT_WORDS, sample_rows, worst_runs
from ..figures.montecarlo import plot_comparison
from ..sim.montecarlo.sweep import SpreadSpec, Uniform
from .context import ReportContext
from .model import Figure, Section, Table
from .sections_verdict import comparison
from .text import loss_cell

#: worst cases shown per candidate and plant
N_WORST = 2


def robustness_section(ctx: ReportContext) -> Section:
    cmp_ = comparison(ctx)
    sp = SpreadSpec().resolve(ctx.profile)
    lk = ctx.linkage
    beam = cmp_.specs.beam
    figs, worst = [], []
    for p in cmp_.plants:
        figs.append(
            Figure(
                f"mc_{p}",
                f"Distributions of every candidate on the {p} plant ({PLANT_WORDS.get(p, p)}), "
                f"the same {cmp_.n} samples for all; dashed: the spec (on the input panel the windup "
                "level: reported, not a failure).",
                plot_comparison(cmp_, p),
            )
        )
        for v in cmp_.verdicts:
            j = v.on[p]
            idx = worst_runs(j, N_WORST)
            rows = sample_rows(v.candidate.loop, idx, n=cmp_.n, seed=cmp_.seed, profile=ctx.profile)
            for i, r in zip(idx, rows, strict=True):
                m = j.sample.metrics
                failed = [s for k, s in enumerate(j.sample.names) if j.sample.fails[i, k]]
                worst.append(
                    [
                        v.label,
                        p,
                        i,
                        ", ".join(failed) or "none",
                        ctx.deg(r["start_bits"]),
                        ctx.deg(r["target_bits"]),
                        r["wind_m_s"],
                        r["load_kg"],
                        r["moving_mass_kg"],
                        r["antenna_radius_m"],
                        float(m["overshoot_deg"][i]),
                        loss_cell(float(m["overshoot_db"][i]), beam),
                        _reached(float(m["time_to_transmit_s"][i])),
                    ]
                )
    lo, hi = lk.operating_range_deg
    return Section(
        "robustness",
        "Robustness: Monte-Carlo over the uncertain parameters",
        [
            f"{cmp_.n} runs per candidate and plant (seed {cmp_.seed}), the same for every "
            f"candidate: the thesis's inconclusive Mm {_pm(sp['moving_mass_kg'])}, Ra "
            f"{_pm(sp['antenna_radius_m'])} and coulomb friction {_pm(sp['coulomb_n'])}, the dead "
            f"zone {_pm(sp['deadzone_up_bits'])}, loads {_range(sp['load_kg'], 'kg')}, wind "
            f"{_range(sp['wind_m_s'], 'm/s')}, start and target anywhere in the operating range "
            f"{lo:.1f}-{hi:.1f} deg (moves of at least {sp['min_move_bits']:g} BITS). Every run is "
            "judged on the true stroke of the actuator (through the kinematics) against the "
            "physical specs of the verdict; on the flexible plant the feedhorn deflection is "
            "not added (where a step drives the actuator into its end stop the model's "
            "deflection is not physical).",
            "The worst cases are the failed runs with the largest overshoot (the runs with the "
            f"largest overshoot when none failed); <code>vsatctl montecarlo --n {cmp_.n} --seed "
            f"{cmp_.seed}</code> draws the same runs (run i has the same parameters).",
        ]
        + (["(Test build: a reduced sweep.)"] if ctx.fast else []),
        tables=[
            Table(
                f"Worst cases ({N_WORST} per candidate and plant)",
                [
                    "candidate",
                    "plant",
                    "run",
                    "failed",
                    "start [deg]",
                    "target [deg]",
                    "wind [m/s]",
                    "load [kg]",
                    "Mm [kg]",
                    "Ra [m]",
                    "overshoot [deg]",
                    "overshoot [dB]",
                    "time to transmit [s]",
                ],
                worst,
            ),
        ],
        figures=figs,
        data={"n": cmp_.n, "seed": cmp_.seed, "plants": list(cmp_.plants)},
    )


def _pm(p) -> str:
    """'+/- 50 %' of a sampled range around its middle (or the fixed value)."""
    if not isinstance(p, Uniform):
        return f"fixed at {p:g}"
    lo, hi = p.low, p.high
    mid = (lo + hi) / 2
    return f"+/- {100 * (hi - lo) / 2 / abs(mid):.0f} %" if mid else f"{lo:g}..{hi:g}"


def _range(p, unit: str) -> str:
    if not isinstance(p, Uniform):
        return f"{p:g} {unit}"
    return f"{p.low:g}-{p.high:g} {unit}"


def _reached(v: float):
    return "not reached" if math.isnan(v) else v
