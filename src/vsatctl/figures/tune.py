"""Tuning figure: every candidate's time to transmit against its Monte-Carlo failure rate,
the Pareto front, the failure limit, the baseline and the verified winner."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import new_figure, save
from .layout import legend_off_data


def plot_tune(result):
    """One panel; returns the figure.  ``result`` is a :class:`~vsatctl.design.tune.TuneResult`."""
    fig, ax = new_figure(1, 1, figsize=(8.5, 5.2))
    lim = result.limit
    rate = np.array([t.failure_rate for t in result.trials]) * 100.0
    obj = np.array([t.objective_s for t in result.trials])
    ok = rate <= lim * 100.0
    ax.scatter(rate[~ok], obj[~ok], s=14, color="0.6", label="candidate over the limit")
    ax.scatter(rate[ok], obj[ok], s=18, color="C0", label="candidate within the limit")
    front = sorted(result.pareto(), key=lambda t: t.failure_rate)
    ax.step(
        [t.failure_rate * 100.0 for t in front],
        [t.objective_s for t in front],
        where="post",
        color="C0",
        lw=1.0,
        label="Pareto front",
    )
    ax.axvline(lim * 100.0, color="C3", ls="--", lw=1.2, label=f"limit {100 * lim:g} %")
    b, w = result.baseline, result.winner
    tuned = "tuned (verified)" if result.verified else "tuned (NOT verified)"
    for v, name, color in ((b, "thesis loop", "C1"), (w, tuned, "C2")):
        lo, hi = v.ci95
        r = v.sample.rate * 100.0
        ax.errorbar(
            [r],
            [v.moves.objective_s],
            xerr=[[r - 100 * lo], [100 * hi - r]],
            fmt="o",
            ms=8,
            color=color,
            capsize=3,
            label=f"{name}: {v.moves.objective_s:.2f} s, {r:.2f} % (95 % CI)",
        )
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("Monte-Carlo failure rate against the physical specs [%]")
    ax.set_ylabel("mean time to transmit, representative moves [s]")
    ax.set_title(f"vsatctl tune: {len(result.trials)} candidates (seed {result.config['seed']})")
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7)
    return fig


def write_tune_figure(result, path: str | Path) -> Path:
    return save(plot_tune(result), path)


__all__ = ["plot_tune", "write_tune_figure"]
