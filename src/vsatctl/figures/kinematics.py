"""Mechanism figures of thesis chapter 2 (Figs 2.11, 2.12, 2.14-2.16)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..kinematics import ElevationLinkage, KinematicsSweep, sweep
from . import new_figure, save


def _mark_operating(ax, linkage: ElevationLinkage, axis: str = "y"):
    for v in linkage.operating_range_deg:
        (ax.axhline if axis == "y" else ax.axvline)(v, color="0.4", ls="--", lw=0.8)


def _axes(ax):
    """(figure, axes) of a new figure when ``ax`` is None, else (None, ``ax``)."""
    return new_figure() if ax is None else (None, ax)


def _finish(ax, title: str, xlabel: str, ylabel: str, **legend):
    """Title, axis labels and grid of one plot; a legend when ``legend`` has its options."""
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(**legend)


def plot_elevation_vs_stroke(sw: KinematicsSweep, linkage: ElevationLinkage, ax=None):
    fig, ax = _axes(ax)
    ax.plot(sw.stroke_m, sw.elevation_deg, lw=2, label="elevation (exact)")
    s = np.asarray(linkage.operating_stroke_range_m)
    ax.plot(
        s,
        sw.fit_slope_deg_per_m * s + sw.fit_intercept_deg,
        "k:",
        label=f"best fit {sw.fit_slope_deg_per_m:.1f} deg/m x + {sw.fit_intercept_deg:.2f} deg",
    )
    _mark_operating(ax, linkage)
    ax.axvline(linkage.lock_stroke_m, color="r", lw=1, label=f"lock {linkage.lock_stroke_m:.4f} m")
    lo, hi = linkage.operating_range_deg
    _finish(
        ax,
        f"Elevation vs actuator stroke ({linkage.profile.name}); operating {lo:g}..{hi:g} deg",
        "actuator stroke LS [m]",
        "elevation [deg]",
        loc="upper left",
        fontsize=8,
    )
    return fig, ax


def plot_transmission(sw: KinematicsSweep, linkage: ElevationLinkage, ax=None):
    fig, ax = _axes(ax)
    ax.plot(sw.elevation_deg, sw.transmission_deg, lw=2)
    ax.axhline(90, color="0.6", lw=0.8)
    _mark_operating(ax, linkage, axis="x")
    _finish(ax, "Transmission angle vs elevation", "elevation [deg]", "transmission angle mu [deg]")
    return fig, ax


def plot_joint_rates(sw: KinematicsSweep, ax=None):
    fig, ax = _axes(ax)
    ax.plot(sw.time_s, sw.crank_rate_deg_s, label="crank = elevation rate omega1")
    ax.plot(sw.time_s, sw.coupler_rate_deg_s, label="coupler (actuator) rate omegaA")
    title = f"Joint rates at constant stroke rate {sw.stroke_rate_m_s:g} m/s"
    _finish(ax, title, "time [s]", "angular rate [deg/s]", fontsize=8)
    return fig, ax


def plot_endpoint_speed(sw: KinematicsSweep, ax=None):
    fig, ax = _axes(ax)
    ax.plot(sw.time_s, sw.endpoint_vx_m_s, label="VX")
    ax.plot(sw.time_s, sw.endpoint_vy_m_s, label="VY")
    ax.plot(sw.time_s, sw.endpoint_speed_m_s, "k", lw=2, label="VR")
    title = f"End-point velocity, R = {sw.radius_m:g} m, stroke rate {sw.stroke_rate_m_s:g} m/s"
    _finish(ax, title, "time [s]", "velocity [m/s]", fontsize=8)
    return fig, ax


def plot_endpoint_direction(sw: KinematicsSweep, ax=None):
    fig, ax = _axes(ax)
    # unwrapped: the direction turns continuously through 180 deg, not by a jump of 360
    theta = np.rad2deg(np.unwrap(np.deg2rad(sw.endpoint_direction_deg)))
    ax.plot(sw.time_s, theta, lw=2)
    _finish(
        ax, "Direction of the end-point velocity thetaR (unwrapped)", "time [s]", "thetaR [deg]"
    )
    return fig, ax


def write_kinematics_figures(
    linkage: ElevationLinkage,
    out_dir: str | Path,
    *,
    stroke_rate_m_s: float = 0.01,
    radius_m: float = 1.0,
) -> list[Path]:
    """Write the five mechanism figures as PNG files in ``out_dir``; return their paths.

    Position figures span the mechanical range (with the operating limits marked); velocity
    figures span the operating range, as in the thesis (the rates diverge at the lock)."""
    mech = sweep(linkage, step_deg=0.25, limits="mechanical")
    oper = sweep(
        linkage,
        step_deg=0.25,
        stroke_rate_m_s=stroke_rate_m_s,
        radius_m=radius_m,
        limits="operating",
    )
    out = Path(out_dir)
    made = []
    for name, (fig, _ax) in (
        ("elevation_vs_stroke.png", plot_elevation_vs_stroke(mech, linkage)),
        ("transmission_angle.png", plot_transmission(mech, linkage)),
        ("joint_rates.png", plot_joint_rates(oper)),
        ("endpoint_velocity.png", plot_endpoint_speed(oper)),
        ("endpoint_direction.png", plot_endpoint_direction(oper)),
    ):
        made.append(save(fig, out / name))
    return made
