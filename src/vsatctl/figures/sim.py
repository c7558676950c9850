"""Closed-loop response figures (thesis Figs 4.36-4.41): position vs desired, velocity, error and
accumulated error, control input."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..sim.run.result import SimResult
from . import new_figure, save
from .degrees import error_axis, mapping_for, position_axis
from .layout import legend_off_data


def plot_results(results: Sequence[SimResult], title: str = "", *, linkage=None):
    """Five panels (position, velocity, error, accumulated error, control input) with degrees
    beside BITS, and a key panel; one colour per result.  Returns the figure.  ``linkage``
    gives the degree axes (default: the built-in profile's, when the results are from it)."""
    from matplotlib.lines import Line2D

    fig, axes = new_figure(3, 2, figsize=(12, 10), sharex=True)
    (ax_p, ax_v), (ax_e, ax_a), (ax_u, ax_key) = axes
    bd = mapping_for(results, linkage)
    target = float(results[0].scenario.target_bits)
    handles = []
    for i, r in enumerate(results):
        c = f"C{i}"
        lab = r.scenario.label or r.scenario.loop_label()
        handles.append(Line2D([], [], color=c, lw=2, label=textwrap.fill(lab, 56)))
        ax_p.plot(r.time_s, r.position_bits, color=c)
        if r.scenario.trajectory is not None or i == 0:
            ax_p.plot(r.time_s, r.desired_bits, color=c, ls="--", lw=1)
        ax_v.plot(r.time_s, r.velocity_bits_s, color=c)
        if r.scenario.trajectory is not None:
            ax_v.plot(r.time_s, np.gradient(r.desired_bits, r.time_s), color=c, ls="--", lw=1)
        ax_e.plot(r.time_s, r.error_bits, color=c)
        if r.scenario.plant == "flexible" and r.beam_bits is not None:
            # the beam's error (reference - where it points, rigid + feedhorn): the beam at the
            # end of each period against the next period's reference
            ax_e.plot(r.time_s[1:], r.desired_bits[1:] - r.beam_bits[:-1], color=c, lw=0.8,
                      ls=":")  # fmt: skip
        ax_a.plot(r.time_s, r.accumulated_error_bits, color=c)
        ax_u.plot(r.time_s, r.u_calculated_bits, color=c, lw=1, ls=":")
        ax_u.plot(r.time_s, r.u_applied_bits, color=c)
    u_max = max(abs(r.u_applied_bits).max() for r in results)
    calc_max = max(abs(r.u_calculated_bits).max() for r in results)
    u_title = "control input"
    if calc_max > 4 * max(u_max, 1):
        ax_u.set_ylim(-1.6 * u_max, 1.6 * u_max)  # keep the applied input readable
        u_title += f" (the calculated input peaks at {calc_max:.3g} bits, beyond this view)"
    ax_u.set_title(u_title, fontsize=9)
    ax_p.set_ylabel("position [BITS]")
    ax_v.set_ylabel("velocity [BITS/s]")
    ax_e.set_ylabel("error [BITS]")
    ax_a.set_ylabel("accumulated error [BITS]")
    ax_u.set_ylabel("control input [bits]")
    position_axis(ax_p, bd)
    error_axis(ax_e, bd, target)
    error_axis(ax_v, bd, target, label="velocity [deg/s] (slope at the target)")
    for ax in (ax_u, ax_a):
        ax.set_xlabel("time [s]")
        ax.tick_params(labelbottom=True)
    for ax in (ax_p, ax_v, ax_e, ax_a, ax_u):
        ax.grid(True, alpha=0.3)
    ax_key.axis("off")
    styles = [
        Line2D([], [], color="0.3", label="measured position, velocity, error; applied input"),
        Line2D([], [], color="0.3", ls="--", lw=1, label="desired (trajectory or target)"),
        Line2D([], [], color="0.3", ls=":", lw=1, label="calculated input (before saturation)"),
    ]
    if any(r.scenario.plant == "flexible" for r in results):
        beam = "error panel, dotted: the beam's (rigid + feedhorn)"
        styles.append(Line2D([], [], color="0.3", ls=":", lw=0.8, label=beam))
    ax_key.legend(handles=handles + styles, loc="center", fontsize=8.5, frameon=False)
    r0 = results[0]
    fig.suptitle(
        title
        or f"{r0.profile_name}: {r0.scenario.start_bits:g} -> "
        f"{r0.scenario.target_bits:g} BITS ({r0.scenario.plant} plant)"
    )
    return fig


def write_results_figure(
    results: Sequence[SimResult], path: str | Path, title: str = "", *, linkage=None
) -> Path:
    return save(plot_results(results, title, linkage=linkage), path)


def plot_positions(
    results: Sequence[SimResult],
    title: str = "",
    *,
    what: str = "position",
    ax=None,
    linkage=None,
    delta: bool = False,
):
    """One panel comparing several runs: ``what`` = position | error | u (applied input), with
    degrees beside BITS.  ``delta`` plots each run's difference from the first (for models
    whose curves coincide), labelled with its largest magnitude."""
    fig = None
    if ax is None:
        fig, ax = new_figure(figsize=(8, 4.4))
    bd = mapping_for(results, linkage)

    def series(r):
        return {"position": r.position_bits, "error": r.error_bits, "u": r.u_applied_bits}[what]

    ref = series(results[0]) if delta else None
    for i, r in enumerate(results):
        lab = r.scenario.label or r.scenario.loop_label()
        y = series(r)
        if delta:
            if i == 0:
                continue
            n = min(len(y), len(ref))
            y = y[:n] - ref[:n]
            lab = f"{lab} (max |difference| {np.max(np.abs(y)):.3g})"
            ax.plot(r.time_s[:n], y, color=f"C{i}", label=lab)
            continue
        ax.plot(r.time_s, y, color=f"C{i}", label=lab)
        if what == "position" and r.scenario.trajectory is not None:
            ax.plot(r.time_s, r.desired_bits, color=f"C{i}", ls="--", lw=0.8)
    if what == "position" and results and not delta:
        ax.axhline(results[0].scenario.target_bits, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("time [s]")
    unit = "BITS" if what != "u" else "bits"
    name = {"position": "position", "error": "error", "u": "applied control input"}[what]
    if delta:
        first = results[0].scenario.label or results[0].scenario.loop_label()
        ax.set_ylabel(f"{name} - {first} [{unit}]")
    else:
        ax.set_ylabel(f"{name} [{unit}]")
    target = float(results[0].scenario.target_bits) if results else 0.0
    if what == "position" and not delta:
        position_axis(ax, bd)
    elif what in ("position", "error"):
        error_axis(ax, bd, target, label=f"{'difference' if delta else 'error'} [deg]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7.5)
    return fig, ax


def plot_deflection(results: Sequence[SimResult], title: str = "", *, ax=None):
    """Feedhorn deflection [um] of several runs on the flexible plant."""
    fig = None
    if ax is None:
        fig, ax = new_figure(figsize=(8, 4.4))
    for i, r in enumerate(results):
        ax.plot(r.time_s, r.feedhorn_deflection_mm * 1000, color=f"C{i}", label=r.scenario.label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("feedhorn deflection [um]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7.5)
    return fig, ax
