"""Design figures (thesis ch. 4-5 style): root locus with the chosen closed-loop poles marked,
step-response comparisons, pole-zero maps in s and z, open-loop Bode, filter responses.

Each ``plot_*`` takes the data object of :mod:`vsatctl.analysis` and an optional axis and
returns ``(fig, ax)``; ``write_*`` functions save PNG/SVG files and return their paths.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis.filter_design import FilterResponse, design_lowpass, design_notch, filter_response
from ..analysis.locus import (
    BodeData,
    PoleZeroMap,
    RootLocus,
    StepComparison,
    bode_data,
    loop_root_locus,
    pole_label,
    pole_zero_map,
    step_comparison,
)
from ..analysis.lti import LoopAnalysis, analyze_loop
from . import new_figure, save
from .layout import avoid_points, legend_off_data, request_labels


def _wrap(text: str, width: int = 90) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) if len(text) > width else text


_BRANCH = ("C0", "C1", "C2", "C3", "C4", "C5", "C6", "C8", "C9")


def _points_extent(points, pad=0.25, min_half_height=None, origin=True):
    pts = np.asarray([p for p in points if np.isfinite(p)], dtype=complex)
    if pts.size == 0:
        return (-1.0, 1.0), (-1.0, 1.0)
    x0, x1 = pts.real.min(), pts.real.max()
    if origin:
        x0, x1 = min(x0, 0.0), max(x1, 0.0)
    span = max(x1 - x0, 1e-3)
    x0, x1 = x0 - pad * span, x1 + pad * span
    h = max(np.abs(pts.imag).max() * (1 + 1.4 * pad), 0.35 * (x1 - x0))
    if min_half_height is not None:
        h = max(h, min_half_height)
    return (x0, x1), (-h, h)


def _label_points(ax, points, fmt=pole_label, color="k", force=False, skip=None):
    """Ask for each point's value beside it (the upper member of a conjugate pair only; equal
    printed values share one label: 'pole -20 (x3)'); :func:`layout.finalize` places them with
    the real text extents, away from the markers and the other labels."""
    groups: dict[str, list] = {}
    for p in points:
        p = complex(p)
        if p.imag < 0 or (skip is not None and skip(p)):
            continue
        key = fmt(p)
        if key in groups:
            groups[key][1] += 1
        else:
            groups[key] = [p, 1]
    request_labels(
        ax,
        [
            (p.real, p.imag, key + (f" (x{n})" if n > 1 else ""), color)
            for key, (p, n) in groups.items()
        ],
        force=force,
    )


def _draw_locus(ax, rl: RootLocus):
    """Branches, open-loop poles and zeros, the chosen closed-loop poles, break-away points."""
    for j in range(rl.loci.shape[1]):
        br = rl.loci[:, j]
        ax.plot(br.real, br.imag, "-", color=_BRANCH[j % len(_BRANCH)], lw=1.4)
    if rl.dt_s is not None:
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), "k--", lw=0.8, label="unit circle")
    p = rl.open_loop_poles
    ax.plot(p.real, p.imag, "x", color="k", ms=9, mew=2, label="open-loop poles")
    if rl.open_loop_zeros.size:
        z = rl.open_loop_zeros
        ax.plot(z.real, z.imag, "o", mfc="none", mec="k", ms=8, mew=1.5, label="open-loop zeros")
    m = rl.marked_poles
    ax.plot(m.real, m.imag, "s", color="C3", ms=7, label="closed-loop poles (chosen gains)")
    if rl.cancelled:
        c = np.asarray(rl.cancelled)
        ax.plot(c.real, c.imag, "x", color="0.5", ms=9, mew=2)
        ax.plot(c.real, c.imag, "o", mfc="none", mec="0.5", ms=10, mew=1.5,
                label="pole-zero cancellation")  # fmt: skip
    if rl.breakaway_points:
        b = np.asarray(rl.breakaway_points)
        ax.plot(b.real, b.imag, "D", color="C2", ms=6, label="break-away / break-in")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvline(0 if rl.dt_s is None else 1, color="0.5", lw=0.6)


def _label_locus(ax, rl: RootLocus, skip=None):
    pts = _interesting(rl)
    avoid_points(ax, [q.real for q in pts], [q.imag for q in pts], 5.5)
    _label_points(ax, rl.marked_poles, color="C3", force=True, skip=skip)
    _label_points(ax, rl.open_loop_zeros, fmt=lambda z: "zero " + pole_label(z), color="0.35",
                  skip=skip)  # fmt: skip
    _label_points(ax, rl.breakaway_points, fmt=lambda z: "break " + pole_label(z), color="C2",
                  skip=skip)  # fmt: skip
    _label_points(ax, rl.open_loop_poles, fmt=lambda z: "pole " + pole_label(z), color="0.2",
                  skip=skip)  # fmt: skip
    _label_points(ax, rl.cancelled, fmt=lambda z: "cancelled " + pole_label(z), color="0.4",
                  skip=skip)  # fmt: skip


def _interesting(rl: RootLocus) -> list[complex]:
    return [
        complex(q)
        for q in (
            *rl.open_loop_poles,
            *rl.open_loop_zeros,
            *rl.marked_poles,
            *rl.breakaway_points,
            *rl.cancelled,
        )
        if np.isfinite(q)
    ]


def _dominant_cluster(rl: RootLocus, xl) -> list[complex] | None:
    """The points around the dominant closed-loop poles (nearest s = 0, or z = 1) when they
    crowd in a view that spans far-away poles and zeros (a detail panel shows them), or None."""
    centre = 0.0 if rl.dt_s is None else 1.0
    marked = [abs(complex(q) - centre) for q in rl.marked_poles if abs(complex(q) - centre) > 0]
    if not marked:
        return None
    radius = 3.0 * min(marked)
    near = [q for q in _interesting(rl) if abs(q - centre) <= radius]
    span = xl[1] - xl[0]
    ext = max(q.real for q in near) - min(q.real for q in near) if near else 0.0
    return near if len(near) >= 3 and ext < 0.25 * span else None


def plot_root_locus(rl: RootLocus, ax=None, *, xlim=None, ylim=None, title=None):
    """Loci (one colour per branch), open-loop poles x and zeros o, the chosen design's
    closed-loop poles as filled squares with their values, break-away points as diamonds.
    When the dominant poles crowd near the origin of a wide view (and the function makes its
    own figure), a detail panel beside it shows them."""
    if rl.dt_s is not None:
        xl, yl = (-1.25, 1.25), (-1.25, 1.25)
    else:
        xl, yl = _points_extent(_interesting(rl))
    xl, yl = xlim or xl, ylim or yl
    fig = None
    cluster = None
    if ax is None:
        if not (xlim or ylim):
            cluster = _dominant_cluster(rl, xl)
        if cluster:
            fig, (ax, detail) = new_figure(
                1, 2, figsize=(12.5, 5.6), gridspec_kw={"width_ratios": [1.25, 1]}
            )
        else:
            fig, ax = new_figure(figsize=(7.5, 5.2))
    _draw_locus(ax, rl)
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    if rl.dt_s is not None:
        ax.set_aspect("equal", adjustable="box")
    if cluster:
        (cx0, cx1), (cy0, cy1) = _points_extent(cluster, pad=0.3, origin=rl.dt_s is None)
        _draw_locus(detail, rl)
        detail.set_xlim(cx0, cx1)
        detail.set_ylim(cy0, cy1)
        detail.set_title(
            f"detail near {'the origin' if rl.dt_s is None else 'z = 1'} (grey box)", fontsize=9.5
        )
        detail.set_xlabel("Real axis" + (" [1/s]" if rl.dt_s is None else " (z-plane)"))
        detail.grid(True, alpha=0.3)
        ax.indicate_inset([cx0, cy0, cx1 - cx0, cy1 - cy0], edgecolor="0.4")
        _label_locus(detail, rl)

        def in_detail(q):
            return cx0 <= q.real <= cx1 and cy0 <= q.imag <= cy1

        _label_locus(ax, rl, skip=in_detail)
    else:
        _label_locus(ax, rl)
    ax.set_xlabel("Real axis" + (" (z-plane)" if rl.dt_s is not None else " [1/s]"))
    ax.set_ylabel("Imaginary axis" + ("" if rl.dt_s is not None else " [rad/s]"))
    ax.set_title(_wrap(title or f"Root locus: {rl.label}", 70), fontsize=9.5)
    ax.grid(True, alpha=0.3)
    if cluster:
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.13), ncols=3, fontsize=7.5)
    else:
        legend_off_data(ax, framealpha=0.9)
    return fig, ax


def plot_pole_zero_map(pz: PoleZeroMap, ax=None, *, title=None, extra=None, labels=True):
    """Poles x and zeros o of one system; the z-plane gets the unit circle.  ``extra`` is an
    optional (label, points) drawn as '+' (e.g. the continuous poles mapped by e^{sT})."""
    fig = None
    if ax is None:
        fig, ax = new_figure(figsize=(6, 5))
    if pz.dt_s is not None:
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), "k--", lw=0.8, label="unit circle")
        ax.set_aspect("equal", adjustable="box")
    ax.plot(pz.poles.real, pz.poles.imag, "x", color="C3", ms=9, mew=2, label="poles")
    if pz.zeros.size:
        ax.plot(
            pz.zeros.real, pz.zeros.imag, "o", mfc="none", mec="C0", ms=8, mew=1.5, label="zeros"
        )
    if extra is not None:
        lbl, pts = extra
        pts = np.asarray(pts, dtype=complex)
        ax.plot(pts.real, pts.imag, "+", color="C2", ms=10, mew=1.2, label=lbl)
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvline(0, color="0.5", lw=0.6)
    if pz.dt_s is None:
        xl, yl = _points_extent([*pz.poles, *pz.zeros])
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
    else:
        ax.set_xlim(-1.15, 1.15)
        ax.set_ylim(-1.15, 1.15)
    avoid_points(ax, [*pz.poles.real, *pz.zeros.real], [*pz.poles.imag, *pz.zeros.imag])
    if labels:
        _label_points(ax, pz.poles, fmt=lambda z: pole_label(z, 4), color="C3", force=True)
    plane = "s-plane" if pz.dt_s is None else f"z-plane, T = {pz.dt_s:g} s"
    ax.set_title(_wrap(title or f"Pole-zero map ({plane}): {pz.label}", 60), fontsize=9.5)
    ax.set_xlabel("Real axis" + (" [1/s]" if pz.dt_s is None else ""))
    ax.set_ylabel("Imaginary axis" + (" [rad/s]" if pz.dt_s is None else ""))
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7.5)
    return fig, ax


def plot_z_plane_zoom(pz: PoleZeroMap, ax, extra=None):
    """A close-up of the z-plane around the poles (they crowd near z = 1 at T = 0.01 s), with
    room for the value labels."""
    plot_pole_zero_map(pz, ax, title=f"close-up near z = 1: {pz.label}", extra=extra)
    pts = np.asarray([*pz.poles], dtype=complex)
    if pts.size:
        x0, x1 = pts.real.min(), max(pts.real.max(), 1.0)
        h = max(np.abs(pts.imag).max(), 0.02)
        pad = 0.3 * max(x1 - x0, 2 * h)
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(-h - pad, h + pad)
        ax.set_aspect("auto")
    return ax


def _bode_axes(axes):
    """(new figure or None, axes): ``axes``, or a new figure's two rows (magnitude, phase)."""
    if axes is not None:
        return None, axes
    return new_figure(2, 1, figsize=(7.5, 6), sharex=True)


def plot_bode(bd: BodeData, axes=None, *, title=None):
    """Magnitude [dB] and phase [deg] of the open loop; gain and phase margins marked."""
    fig, axes = _bode_axes(axes)
    am, ap = axes
    w = bd.omega_rad_s
    am.semilogx(w, bd.magnitude_db, lw=1.6)
    ap.semilogx(w, bd.phase_deg, lw=1.6)
    am.axhline(0, color="0.4", lw=0.8, ls="--")
    # the unwrapped phase may start at -180 - k 360: draw the -180 line of the same branch
    ref = -180.0 + 360.0 * round((np.median(bd.phase_deg) + 180.0) / 360.0)
    ap.axhline(ref, color="0.4", lw=0.8, ls="--")
    m = bd.margins
    if math.isfinite(m.gain_crossover_rad_s):
        for a in axes:
            a.axvline(m.gain_crossover_rad_s, color="C3", lw=0.8, ls=":")
        ap.annotate(
            f"PM {m.phase_margin_deg:.1f}° at {m.gain_crossover_rad_s:.3g} rad/s",
            (m.gain_crossover_rad_s, ref + m.phase_margin_deg),
            xytext=(3, 3),
            textcoords="offset points",
            fontsize=8,
            color="C3",
        )
    if math.isfinite(m.phase_crossover_rad_s) and math.isfinite(m.gain_margin_db):
        for a in axes:
            a.axvline(m.phase_crossover_rad_s, color="C2", lw=0.8, ls=":")
        am.annotate(
            f"GM {m.gain_margin_db:.1f} dB at {m.phase_crossover_rad_s:.3g} rad/s",
            (m.phase_crossover_rad_s, -m.gain_margin_db),
            xytext=(3, -10),
            textcoords="offset points",
            fontsize=8,
            color="C2",
        )
    else:
        am.text(
            0.02,
            0.05,
            "GM infinite (phase never crosses -180°)",
            transform=am.transAxes,
            fontsize=8,
            color="C2",
        )
    if bd.dt_s is not None:
        for a in axes:
            a.axvline(math.pi / bd.dt_s, color="k", lw=0.8, ls="-.")
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [rad/s]")
    am.set_title(_wrap(title or f"Open-loop Bode: {bd.label}"), fontsize=9.5)
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    return fig, axes


def plot_step_comparison(sc: StepComparison, ax=None, *, target: float = 1.0, title=None):
    """Unit-step responses of several designs with their overshoot / rise / settling."""
    fig = None
    if ax is None:
        fig, ax = new_figure(figsize=(7.5, 4.8))
    styles = ("-", "--", "-.", ":")
    for i, (lb, y, c) in enumerate(zip(sc.labels, sc.responses, sc.characteristics, strict=True)):
        os_ = (
            "unstable"
            if not math.isfinite(c.final_value)
            else (
                f"OS {c.overshoot_pct:.1f} %, Tr {c.rise_time_s:.3g} s, "
                f"Ts {c.settling_time_s:.3g} s"
            )
        )
        ax.plot(sc.time_s, y, styles[i % 4], lw=1.6, label=f"{lb}  ({os_})")
    ax.axhline(target, color="k", lw=0.8, ls="--", label="target")
    top = max((float(np.nanmax(y)) for y in sc.responses if np.all(np.isfinite(y))), default=1.5)
    ax.set_ylim(min(0.0, ax.get_ylim()[0]), min(max(1.15 * top, 1.1), 3.0))
    ax.set_xlim(sc.time_s[0], sc.time_s[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("amplitude (unit step)")
    head = title or sc.title
    ys = [np.asarray(y, float) for y in sc.responses]
    if len(ys) > 1 and all(np.all(np.isfinite(y)) for y in ys):
        gap = max(float(np.max(np.abs(y - ys[0]))) for y in ys[1:])
        if gap < 0.02 * abs(target):  # curves on top of each other: say by how much
            head += f" (the responses differ by at most {gap:.2g})"
    ax.set_title(_wrap(head), fontsize=9.5)
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, loc="lower right", fontsize=7.5)
    return fig, ax


def plot_filter_response(fr: FilterResponse, axes=None, *, title=None):
    """|G| [dB] and phase of a filter: continuous G(jw) and the firmware's G(e^{jwT})."""
    fig, axes = _bode_axes(axes)
    am, ap = axes
    w = fr.omega_rad_s
    am.semilogx(
        w,
        20 * np.log10(np.maximum(fr.continuous_magnitude, 1e-12)),
        lw=1.6,
        label="continuous G(s)",
    )
    am.semilogx(
        w,
        20 * np.log10(np.maximum(fr.discrete_magnitude, 1e-12)),
        "--",
        lw=1.4,
        label=f"backward Euler, T = {fr.design.dt_s:g} s",
    )
    ap.semilogx(w, fr.continuous_phase_deg, lw=1.6)
    ap.semilogx(w, fr.discrete_phase_deg, "--", lw=1.4)
    d = fr.design
    key = d.params.get("wn_rad_s", d.params.get("wc_rad_s"))
    name = "ωn" if d.kind == "notch" else "ωc"
    for a in axes:
        a.axvline(key, color="C3", lw=0.8, ls=":")
        a.axvline(math.pi / d.dt_s, color="k", lw=0.8, ls="-.")
        a.grid(True, which="both", alpha=0.3)
    from matplotlib.ticker import NullLocator

    top = am.secondary_xaxis("top")  # the marked frequencies named above the plot, off the data
    top.set_xticks([key, math.pi / d.dt_s], [f"{name} {key:g}", f"π/T {math.pi / d.dt_s:.3g}"])
    top.tick_params(labelsize=8)
    top.get_xticklabels()[0].set_color("C3")
    top.xaxis.set_minor_locator(NullLocator())
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [rad/s]")
    legend_off_data(am, fontsize=8)
    if title is None:
        title = f"{d.kind}: {d.continuous_text()}\n{d.difference_equation()}"
    am.set_title(title, fontsize=9)
    return fig, axes


# --- writers -----------------------------------------------------------------------------------
def _filters_of(analysis: LoopAnalysis):
    spec = analysis.controller.spec
    out = []
    if spec is None:
        return out
    if spec.kind in ("pi-notch", "notch") and spec.notch is not None:
        n1, n2 = spec.notch_poles
        out.append(("notch", design_notch(spec.notch[0], spec.notch[1], n1, n2, analysis.dt_s)))
    if spec.kind == "pid-lpf" and spec.lpf is not None:
        out.append(("lowpass", design_lowpass(spec.lpf[0], spec.lpf[1], analysis.dt_s)))
    return out


def write_analysis_figures(analysis: LoopAnalysis, directory, *, ext: str = "png") -> list[Path]:
    """Root locus, step response, pole-zero map (s, and z when discrete), open-loop Bode and
    the controller's filter responses for one analysed loop."""
    d = Path(directory)
    paths = []
    fig, _ = plot_root_locus(loop_root_locus(analysis))
    paths.append(save(fig, d / f"root_locus.{ext}"))
    sc_items = [analysis]
    labels = [analysis.controller.label]
    if analysis.delay is not None:
        sc_items.append(analysis.delay.closed_loop)
        labels.append(
            f"with Pade-{analysis.delay.pade_order} delay of {analysis.delay.delay_s:g} s"
        )
    sc = step_comparison(sc_items, labels=labels, title=f"Step response on {analysis.plant.label}")
    fig, _ = plot_step_comparison(sc)
    paths.append(save(fig, d / f"step.{ext}"))
    pz_s = pole_zero_map(analysis.closed_loop, "closed loop")
    if analysis.discrete is not None:
        disc = analysis.discrete
        fig, axes = new_figure(1, 3, figsize=(15, 5))
        plot_pole_zero_map(pz_s, axes[0])
        pz_z = pole_zero_map(
            disc.closed_loop,
            f"closed loop ({disc.spec.plant_method} plant, {disc.spec.controller_method} ctrl)",
        )
        extra = ("e^{sT} of the s-plane poles", disc.sampled_poles) if disc.sampled_poles else None
        plot_pole_zero_map(pz_z, axes[1], extra=extra, labels=False)  # values: the close-up
        plot_z_plane_zoom(pz_z, axes[2], extra=extra)
    else:
        fig, _ = plot_pole_zero_map(pz_s)
    paths.append(save(fig, d / f"pzmap.{ext}"))
    fig, _ = plot_bode(bode_data(analysis.open_loop, label=analysis.controller.label))
    paths.append(save(fig, d / f"bode.{ext}"))
    if analysis.discrete is not None:
        fig, _ = plot_root_locus(loop_root_locus(analysis, discrete=True))
        paths.append(save(fig, d / f"root_locus_z.{ext}"))
    for name, design in _filters_of(analysis):
        fig, _ = plot_filter_response(filter_response(design))
        paths.append(save(fig, d / f"filter_{name}.{ext}"))
    return paths


def write_filter_figure(design, path) -> Path:
    fig, _ = plot_filter_response(filter_response(design))
    return save(fig, path)


#: Table 4-3's four gain sets (Kp, Ki); the thesis printed the last as 2.4 but computed 2.45
TABLE_4_3_GAINS = ((5.0, 25.0), (1.45, 5.0), (1.45, 2.0), (2.45, 5.0))


def _locus_figure(analysis: LoopAnalysis, title: str, path: Path) -> Path:
    """The loop's root locus, titled, saved to ``path``."""
    fig, _ = plot_root_locus(loop_root_locus(analysis), title=title)
    return save(fig, path)


def _steps_figure(analyses: list[LoopAnalysis], labels, title: str, t_final_s: float, path: Path):
    """The loops' step responses in one plot (see :func:`step_comparison`), saved to ``path``."""
    sc = step_comparison(analyses, labels=labels, title=title, t_final_s=t_final_s)
    fig, _ = plot_step_comparison(sc)
    return save(fig, path)


def write_thesis_figures(directory, profile=None, *, ext: str = "png") -> list[Path]:
    """The thesis's design figures recomputed: Figs 4.1, 4.4 (P and lead loci), 4.14 (PI steps),
    4.15-4.18 (PI loci), Table 4-3 z-plane, 5.10-5.12 (PI-notch), 5.23 (PID +- LPF), filters."""
    from ..control import ControllerSpec

    d = Path(directory)
    paths = []

    def loop(plant, spec):
        return analyze_loop(plant, spec, profile=profile)

    paths.append(
        _locus_figure(
            loop("actuator", ControllerSpec("p", kp=1.0)),
            "Fig. 4.1: root locus of the uncompensated (P) system",
            d / f"fig_4_1_root_locus_p.{ext}",
        )
    )
    paths.append(
        _locus_figure(
            loop("actuator", ControllerSpec("lead")),
            "Fig. 4.4: lead 300 (s+20)/(s+300) (cancels the plant pole at -20)",
            d / f"fig_4_4_root_locus_lead.{ext}",
        )
    )
    gains = ((5.0, 25.0), (1.45, 5.0), (1.45, 2.0), (2.4, 5.0))
    pis = [loop("actuator", ControllerSpec("pi", kp=kp, ki=ki)) for kp, ki in gains]
    title = "Fig. 4.14: PI step responses (actuator model)"
    paths.append(_steps_figure(pis, None, title, 5.0, d / f"fig_4_14_pi_steps.{ext}"))
    for a, fig_no in zip(pis, ("4_15", "4_16", "4_17", "4_18"), strict=True):
        title = f"Fig. {fig_no.replace('_', '.')}: root locus, {a.controller.label}"
        paths.append(_locus_figure(a, title, d / f"fig_{fig_no}_root_locus_pi.{ext}"))
    # Table 4-3: the z-plane poles of its four gain sets, closed loop sampled vs firmware
    fig, axes = new_figure(2, 2, figsize=(12, 8.5))
    for ax, (kp, ki) in zip(axes.ravel(), TABLE_4_3_GAINS, strict=True):
        a = analyze_loop(
            "actuator", ControllerSpec("pi", kp=kp, ki=ki), profile=profile, discrete=True
        )
        pz = pole_zero_map(a.discrete.closed_loop, f"Kp {kp:g}, Ki {ki:g}")
        plot_z_plane_zoom(pz, ax, extra=("Table 4-3 (e^{sT})", a.discrete.sampled_poles))
        ax.set_title(f"Kp {kp:g}, Ki {ki:g}: close-up near z = 1", fontsize=9.5)
    fig.suptitle(
        "Table 4-3: closed-loop poles in the z-plane, zoh plant + backward-Euler PI "
        f"(T = {a.dt_s:g} s), against e^(sT) of the continuous poles",
        fontsize=10,
    )
    paths.append(save(fig, d / f"table_4_3_z_plane.{ext}"))
    notch = [
        loop("flexible-thesis", ControllerSpec("pi-notch", kp=2.5, ki=4.0, notch_poles=(n, n)))
        for n in (20.0, 30.0)
    ]
    for a, n in zip(notch, (20, 30), strict=True):
        title = f"Fig. 5.{10 if n == 20 else 11}: PI-notch, filter poles -{n} (eq. 5.2 plant)"
        path = d / f"fig_5_{10 if n == 20 else 11}_root_locus_pi_notch.{ext}"
        paths.append(_locus_figure(a, title, path))
    labels = ["filter poles at -20", "filter poles at -30"]
    title = "Fig. 5.12: PI-notch step responses"
    paths.append(_steps_figure(notch, labels, title, 12.0, d / f"fig_5_12_pi_notch_steps.{ext}"))
    pid = [
        loop("actuator", ControllerSpec("pid", kp=2.0, ki=3.0, kd=0.25)),
        loop("actuator", ControllerSpec("pid-lpf", kp=2.0, ki=3.0, kd=0.25)),
    ]
    labels = ["PID without low-pass", "PID with low-pass"]
    title = "Fig. 5.23: PID with and without the low-pass"
    paths.append(_steps_figure(pid, labels, title, 5.0, d / f"fig_5_23_pid_lpf_steps.{ext}"))
    title = "Fig. 5.21: root locus, PID with the low-pass"
    paths.append(_locus_figure(pid[1], title, d / f"fig_5_21_root_locus_pid_lpf.{ext}"))
    paths.append(
        write_filter_figure(design_notch(16.0, 0.05, 20.0, 20.0), d / f"eq_5_9_notch.{ext}")
    )
    paths.append(write_filter_figure(design_lowpass(82.0, 0.7), d / f"eq_5_12_lowpass.{ext}"))
    return paths
