"""Monte-Carlo figure: the metric distributions against the specs, overshoot against the move
size, and the worst cases' responses (re-simulated with their parameters)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from . import new_figure, save
from .layout import legend_off_data


def _hist(ax, values, limit, label, unit, color="C0", what="spec"):
    v = np.asarray(values, float)
    finite = v[np.isfinite(v)]
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        if hi == lo:  # every run the same (e.g. no final error at all): one narrow bar at it
            w = (limit if limit else max(abs(lo), 1.0)) / 50
            bins = np.array([lo - w / 2, lo + w / 2]) if lo != 0 else np.array([0.0, w])
        elif np.all(finite == np.round(finite)) and hi - lo < 60:  # integers: one bar each
            bins = np.arange(lo - 0.5, hi + 1.5)
        else:
            bins = min(60, max(10, int(np.sqrt(finite.size))))
        ax.hist(finite, bins=bins, color=color, alpha=0.8)
    if limit is not None:
        ax.axvline(limit, color="C3", lw=1.2, ls="--", label=f"{what} {limit:g} {unit}")
        legend_off_data(ax, fontsize=7)
    missing = v.size - finite.size
    note = f" ({missing} not reached)" if missing else ""
    ax.set_xlabel(f"{label} [{unit}]{note}")
    ax.set_ylabel("runs")
    ax.grid(True, alpha=0.3)


def plot_montecarlo(result, title: str = "", *, n_responses: int = 3):
    """Six panels; returns the figure.  ``result`` is a :class:`MonteCarloResult`."""
    fig, axes = new_figure(2, 3, figsize=(14, 7.8))
    v = result.values
    sp = result.failures["specs"]
    # issue 15: the physical specs (the windup line marks a count, not a failure)
    _hist(axes[0, 0], v["overshoot_deg"], sp["overshoot_max_deg"], "overshoot", "deg")
    band = f"settling to +/-{sp['settling_band_deg']:g} deg"
    _hist(axes[0, 1], v["settling_abs_s"], sp["max_settling_s"], band, "s", "C1")
    _hist(axes[0, 2], v["final_error_deg"], sp["final_error_max_deg"], "|final error|", "deg", "C2")
    _hist(axes[1, 0], v["peak_u_bits"], sp["windup_u_bits"], "peak calculated input", "bits",
          what="windup above")  # fmt: skip
    ax = axes[1, 1]
    failed = v["score"] > 1
    move = np.abs(v["move_bits"])
    n_fail = int(np.count_nonzero(failed))
    # the failures first and small, the passing runs over them: the colour that dominates the
    # picture is the one that dominates the sweep
    ax.scatter(move[failed], v["overshoot_deg"][failed], s=3, color="C3", alpha=0.6,
               label=f"fails ({n_fail}, {100 * n_fail / max(len(move), 1):.1f} %)")  # fmt: skip
    ax.scatter(move[~failed], v["overshoot_deg"][~failed], s=3, color="C0", alpha=0.6,
               label=f"meets specs ({len(move) - n_fail})")  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("|move| [BITS]")
    ax.set_ylabel("overshoot [deg]")
    ax.grid(True, alpha=0.3, which="both")
    legend_off_data(ax, fontsize=7, markerscale=3)
    ax = axes[1, 2]
    k = min(n_responses, len(result.worst))
    if k:
        from ..kinematics import ElevationLinkage
        from ..sim.run.batch import simulate_batch
        from .degrees import BitsDegrees, error_axis

        pairs = [result.worst_scenario(i) for i in range(k)]
        for i, (sc, prof) in enumerate(pairs):
            r = simulate_batch([sc], prof, series=True).sim_result(0, sc)
            ax.plot(r.time_s, r.position_bits - sc.target_bits, color=f"C{i}", label=sc.label)
            if sc.trajectory is not None:
                ax.plot(r.time_s, r.desired_bits - sc.target_bits, color=f"C{i}", lw=0.7, ls="--")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_ylim(*_zoom(ax))
        sc0, prof0 = pairs[0]
        error_axis(ax, BitsDegrees(ElevationLinkage(prof0)), float(sc0.target_bits),
                   label="position - target [deg] (worst 1)")  # fmt: skip
        legend_off_data(ax, fontsize=7)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position - target [BITS] (dashed: desired)")
    ax.set_title("worst cases", fontsize=9)
    ax.grid(True, alpha=0.3)
    f = result.failures
    ctrl = result.config["controller"]["kind"].upper()
    traj = trajectory_text(result.config.get("trajectory"), result.config.get("shaper"))
    text = title or (
        f"Monte-Carlo: {ctrl}, {traj}, on the {result.config['plant']} plant, n = {result.n}, "
        f"seed {result.seed}: {100 * f['rate']:.2f} % fail the specs"
    )
    fig.suptitle("\n".join(textwrap.wrap(text, 120)))  # a long loop's title in lines
    return fig


#: the panels of :func:`plot_comparison`: (metric, axis label, unit, spec field or None)
ECDF_PANELS = (
    ("overshoot_deg", "overshoot", "deg", "overshoot_max_deg"),
    ("final_error_deg", "|final error|", "deg", "final_error_max_deg"),
    ("time_to_transmit_s", "time to transmit", "s", "max_time_to_transmit_s"),
    ("settling_after_plan_s", "settling after the planned move", "s", "max_settling_s"),
    ("inhibit_s", "time with transmission inhibited", "s", None),
    ("peak_u_bits", "peak calculated input", "bits", "windup_u_bits"),
)


def plot_comparison(comparison, plant: str, title: str = ""):
    """Six panels of empirical distributions (fraction of runs at or below a value), one line
    per candidate, the spec limit dashed; ``comparison`` is a
    :class:`~vsatctl.design.compare.Comparison`, ``plant`` one of its plants.  A run that never
    reached a value (NaN) is counted at the right end (never at or below any value)."""
    fig, axes = new_figure(2, 3, figsize=(14, 7.8))
    specs = comparison.specs
    for ax, (metric, label, unit, limit_field) in zip(axes.flat, ECDF_PANELS, strict=True):
        for i, v in enumerate(comparison.verdicts):
            j = v.on[plant]
            x = np.asarray(j.sample.metrics[metric], float)
            if metric.startswith("final_error"):
                x = np.abs(x)
            n = x.size
            xs = np.sort(x[np.isfinite(x)])
            if xs.size:
                ys = np.arange(1, xs.size + 1) / n
                ax.step(xs, ys, where="post", color=f"C{i}", lw=1.2, label=v.label)
        limit = getattr(specs, limit_field) if limit_field else None
        if limit is not None:
            ax.axvline(limit, color="k", lw=1.0, ls="--", label=f"spec {limit:g} {unit}")
        ax.set_xlabel(f"{label} [{unit}]")
        ax.set_ylabel("fraction of runs <= value")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
        if metric in ("overshoot_deg", "final_error_deg"):  # >= 0, from hundredths to tens
            ax.set_xscale("symlog", linthresh=0.01)
            ax.set_xlim(left=0.0)
        elif metric == "peak_u_bits":  # > 0; a wound-up integrator asks for thousands
            ax.set_xscale("log")
    legend_off_data(axes[0, 0], fontsize=7)
    fig.suptitle(
        title
        or f"{plant} plant: {comparison.n} runs per candidate (seed {comparison.seed}), "
        "the same samples for all"
    )
    return fig


def trajectory_text(traj: dict | None, shaper: dict | None = None) -> str:
    """A sweep's trajectory[ + shaper] from its config's dicts (``TrajectorySpec.label``,
    ``ShaperSpec.label``): 'no trajectory', 'trapezoid V 350 BITS/s, A 350 BITS/s^2' or
    'S-curve V 500 (540 down) BITS/s, ... + MZV shaper (2.55 Hz, zeta 0.05)'."""
    from ..control.shaper import ShaperSpec
    from ..control.trajectory import TrajectorySpec

    text = TrajectorySpec(**traj).label() if traj else "no trajectory"
    return text + (f" + {ShaperSpec(**shaper).label()}" if shaper else "")


def _zoom(ax):
    """The plotted range of the responses with a margin (the approach and the settling both
    shown; never wider than the data)."""
    ys = np.concatenate([ln.get_ydata() for ln in ax.get_lines() if len(ln.get_ydata()) > 2])
    ys = ys[np.isfinite(ys)]
    lo, hi = (float(ys.min()), float(ys.max())) if ys.size else (-10.0, 10.0)
    pad = max(0.08 * (hi - lo), 2.0)
    return lo - pad, hi + pad


def write_montecarlo_figure(result, path: str | Path, title: str = "") -> Path:
    return save(plot_montecarlo(result, title), path)
