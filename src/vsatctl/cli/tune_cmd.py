"""`vsatctl tune`: robust automatic design of the loop against the physical specs (issue 15)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

from rich.table import Table

from ..errors import ConfigError
from . import common as cm
from .common import Opt

#: spec options -> (PhysicalSpecs field, help)
SPEC_OPTIONS = {
    "final_error_deg": (
        "final_error_max_deg", "Spec: |final pointing error| [deg] (profile: 0.1)."
    ),
    "overshoot_deg": ("overshoot_max_deg", "Spec: transient overshoot [deg] (profile: 0.2)."),
    "transmit_deg": ("transmit_error_deg", "Time to transmit: error below [deg] (profile: 0.2)."),
    "inhibit_deg": ("transmit_inhibit_deg", "Transmit-inhibit threshold [deg] (profile: 0.5)."),
    "band_deg": ("settling_band_deg", "Spec: settling band +/- [deg] (profile: 0.05)."),
    "max_overshoot_pct": (
        "max_overshoot_pct", "Optional percent spec: overshoot [% of the move]."
    ),
    "max_transmit_s": ("max_time_to_transmit_s", "Optional spec: time to transmit [s]."),
}  # fmt: skip


BudgetOpt = Annotated[int, Opt("--budget", help="Candidate evaluations.")]
NOpt = Annotated[int, Opt("--n", help="Monte-Carlo samples per candidate.")]
VerifyNOpt = Annotated[
    int, Opt("--verify-n", help="Fresh Monte-Carlo samples to verify the winner.")
]
MaxFailurePctOpt = Annotated[
    float, Opt("--max-failure-pct", help="Constraint: Monte-Carlo failure rate [%].")
]
PlantOpt = Annotated[str, Opt("--plant", help="Plant of every candidate: nonlinear or flexible.")]
SettleWindowOpt = Annotated[
    float, Opt("--settle-window", help="Simulated time after the planned move [s].")
]
WriteProfileOpt = Annotated[
    Path | None,
    Opt(
        "--write-profile",
        help="Write a copy of the profile with the winning [loop] (an existing file needs "
        "--force).",
        callback=cm.out_file_callback("--write-profile"),
    ),
]


@cm.spec_options(SPEC_OPTIONS)
def tune(
    budget: BudgetOpt = 200,
    seed: cm.SeedOpt = 0,
    n: NOpt = 1000,
    verify_n: VerifyNOpt = 20000,
    max_failure_pct: MaxFailurePctOpt = 1.0,
    workers: cm.WorkersOpt = None,
    scheduler: cm.SchedulerOpt = None,
    plant: PlantOpt = "nonlinear",
    settle_window: SettleWindowOpt = 10.0,
    specs: dict | None = None,
    write_profile: WriteProfileOpt = None,
    force: cm.ForceOpt = False,
    plot: cm.PlotOpt = None,
    profile: cm.ProfileOpt = None,
    json: cm.JsonOpt = False,
) -> None:
    """Tune the loop against the physical pointing specs and verify the winner.

    Searches the controller kind and gains, feed-forward, anti-windup, the trajectory (none,
    trapezoid or S-curve with its jerk and down speed) and the input shaper (kind, damping
    ratio at the profile's feedhorn mode), starting from the thesis's loop and the beyond-PI
    loop; minimises the mean time to transmit over representative moves subject to the
    Monte-Carlo failure rate against the physical specs (nonlinear plant, every effect, default
    spread), then verifies the winner on a fresh larger sample with a 95 % confidence interval.
    """
    from ..design.specs import PhysicalSpecs
    from ..design.tune import tune as run_tune
    from ..design.tune import write_profile as write_loop

    prof = cm.get_profile(profile)
    physical = PhysicalSpecs.from_profile(prof, **specs)
    if not (0 < max_failure_pct < 100):
        raise ConfigError(
            f"--max-failure-pct must be within 0..100 (exclusive), got {max_failure_pct:g}"
        )
    t0 = time.perf_counter()
    with cm.progress_bar(json) as update:
        result = run_tune(
            budget=budget,
            seed=seed,
            n=n,
            verify_n=verify_n,
            max_failure_rate=max_failure_pct / 100.0,
            specs=physical,
            profile=prof,
            settle_window_s=settle_window,
            plant=plant,
            workers=workers,
            scheduler=scheduler,
            progress=update,
        )
    elapsed = time.perf_counter() - t0
    if write_profile is not None:
        write_loop(result, write_profile, profile)
    if plot is not None:
        from ..figures.tune import write_tune_figure

        write_tune_figure(result, plot)
    if json:
        cm.emit_json(result.to_dict())
        return
    _print_run(result, prof.name, budget, seed, elapsed, write_profile, plot)


def _print_run(result, profile_name: str, budget: int, seed: int, elapsed: float,
               write_profile: Path | None, plot: Path | None) -> None:
    """The result's tables, the time taken and the files written."""
    from ..design.tune import profile_has_loop

    _print(result.to_dict(), profile_name)
    cm.stdout.print(f"{budget} candidates and the verification in {elapsed:.1f} s (seed {seed})")
    for path in (write_profile, plot):
        if path is not None:
            cm.stdout.print(f"wrote {path}")
    if write_profile is not None and not profile_has_loop():
        cm.stdout.print(
            "note: this vsatctl's profile model has no [loop] section yet, so the copy is not "
            "loadable with --profile; its [loop] uses the field names of ControllerSpec, "
            "TrajectorySpec and HardwareEffects"
        )


def _rate(r: float, ci=None) -> str:
    s = f"{100 * r:.2f} %"
    if ci is not None:
        s += f" [{100 * ci[0]:.2f}, {100 * ci[1]:.2f}]"
    return s


def _print(d: dict, profile_name: str) -> None:
    lim = d["max_failure_rate"]
    if d["verified"]:
        head = f"tuned loop ({profile_name}): passes, verified on {d['verify_n']} fresh samples"
    elif d["feasible"]:
        head = "tuned loop: met the limit on the tuning sample but NOT on the verification"
    else:
        head = f"NO candidate met the failure limit of {_rate(lim)}: lowest failure rate shown"
    t = Table(title=head, header_style="bold")
    t.add_column("")
    t.add_column("tuned")
    t.add_column("thesis (baseline)")
    base = d["baseline"]
    t.add_row("loop", d["label"], base["label"])
    t.add_row("mean time to transmit [s]", cm.fmt(d["objective_s"]), cm.fmt(base["objective_s"]))
    t.add_row(
        f"failure rate, {d['verify_n']} runs [95 % CI]",
        _rate(d["failure_rate"], d["failure_rate_ci95"]),
        _rate(base["failure_rate"], base["failure_rate_ci95"]),
    )
    for name in d["by_spec"]:
        label = "failed any spec" if name == "any" else f"failed {name.replace('_', ' ')}"
        t.add_row(label, str(d["by_spec"][name]), str(base["by_spec"][name]))
    t.add_row("calculated input above 255 (windup)", str(d["windup"]), str(base["windup"]))
    cm.stdout.print(t)
    gain = d["improvement_pct"]
    if gain is not None:
        side = "below" if gain >= 0 else "above"
        cm.stdout.print(f"mean time to transmit {abs(gain):.1f} % {side} the thesis's loop's")
    m = Table(title="tuned loop on the representative moves (nominal plant)", header_style="bold")
    for col in ("move [deg]", "transmit [s]", "settle [s]", "overshoot [deg]", "final [deg]"):
        m.add_column(col, justify="right")
    for row in d["moves"]:
        m.add_row(
            f"{row['start_deg']:g} -> {row['target_deg']:g}",
            *(
                cm.fmt(row[k]) if row[k] is not None else "not reached"
                for k in (
                    "time_to_transmit_s",
                    "settling_abs_s",
                    "overshoot_deg",
                    "final_error_deg",
                )
            ),
        )
    cm.stdout.print(m)
    p = Table(title="Pareto front (tuning sample)", header_style="bold")
    for col in ("trial", "time to transmit [s]", "failure rate", "loop"):
        p.add_column(col)
    for row in d["pareto"]:
        p.add_row(
            str(row["number"]), cm.fmt(row["objective_s"]), _rate(row["failure_rate"]), row["label"]
        )
    cm.stdout.print(p)
