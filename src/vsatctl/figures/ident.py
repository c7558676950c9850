"""Identification figures: open-loop step fit (thesis Figs 3.3-3.5), feedhorn free vibration
(Figs 5.2, 5.3), spectrum with the cutoff (Fig. 5.18), dead-zone stalls (Fig. 3.12)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..ident.deadzone import DeadzoneResult
from ..ident.io import LogData
from ..ident.modal import ModeResult
from ..ident.spectrum import SpectrumResult, amplitude_spectrum
from ..ident.step import OpenLoopResult, StepLog, openloop_step_bits
from . import new_figure, save
from .layout import avoid_points, legend_off_data, request_labels


def source_label(source: str) -> str:
    """A log's name for a legend: the file name, or the description of a synthetic log
    ('<synthetic P-control step>' -> 'synthetic P-control step')."""
    s = str(source)
    if s.startswith("<") and s.endswith(">"):
        return s[1:-1]
    return Path(s).name


def plot_openloop(result: OpenLoopResult, steps: Sequence[StepLog], path: str | Path) -> Path:
    """One column per run (thesis Figs 3.4, 3.5): data, fitted eq. 3.8 and the linear part
    (slope O.Lm, intercept O.Lc, from tau = 5/a on), with the residuals below."""
    n = len(steps)
    fig, axes = new_figure(
        2,
        n,
        figsize=(5.5 * n, 6.0),
        squeeze=False,
        sharex="col",
        gridspec_kw={"height_ratios": [3, 1]},
    )
    for i, (st, run) in enumerate(zip(steps, result.runs, strict=False)):
        ax, axr = axes[0, i], axes[1, i]
        tau, y = st.tau_s, st.position_bits
        ax.plot(tau, y, ".", ms=3, color="0.35", label=source_label(st.source))
        tt = np.linspace(min(tau[0], 0.0), tau[-1], 400)
        # per-run thesis values; the lsq joint values (its per-run y(0) from the run's own fit)
        c, a = (run.c, run.a) if result.method == "thesis" else (result.c, result.a)
        y0 = run.y0_bits
        fit = openloop_step_bits(tt, c=c, a_per_s=a, amp_bits=st.amp_bits, y0_bits=y0)
        ax.plot(tt, fit, "-", color="C0", lw=1.2, label=f"eq. 3.8: c = {c:.4g}, a = {a:.4g} 1/s")
        m, b = c * st.amp_bits, y0 - c * st.amp_bits / a
        tl = np.array([0.0, tau[-1]])
        ax.plot(tl, m * tl + b, ":", color="C3", lw=1, label=f"linear: O.Lm {m:.4g}, O.Lc {b:.6g}")
        ax.axvline(run.linear_from_s, color="C3", lw=0.6, ls="--", label="5/a")
        resp = tau >= 0
        model = openloop_step_bits(tau[resp], c=c, a_per_s=a, amp_bits=st.amp_bits, y0_bits=y0)
        axr.plot(tau[resp], y[resp] - model, ".", ms=3, color="0.35")
        ax.set_title(f"PWM {st.amp_bits:g} bits", fontsize=10)
        ax.set_ylabel("position [BITS]")
        ax.grid(True, alpha=0.3)
        legend_off_data(ax, fontsize=7, loc="upper left")
        axr.axhline(0, color="0.5", lw=0.8)
        axr.set_xlabel("time after the step [s]")
        axr.set_ylabel("residual [BITS]")
        axr.grid(True, alpha=0.3)
    fig.suptitle(
        f"Open-loop step ({result.method}): c = {result.c:.4g} BITS/(bit s), "
        f"a = {result.a:.4g} 1/s, MSE {result.mse_bits2:.3g} BITS$^2$",
        fontsize=11,
    )
    return save(fig, path)


def plot_mode(log_t, log_x, result: ModeResult, path: str | Path) -> Path:
    """The free vibration with the fitted decay and the log-decrement peaks; its spectrum."""
    fig, (ax, axf) = new_figure(2, 1, figsize=(8, 6.5))
    t = np.asarray(log_t)
    x = np.asarray(log_x)
    ax.plot(t, x, lw=0.7, color="0.3", label="log")
    m = t >= result.t_start_s
    ax.plot(t[m], result.fit.model(t[m]), lw=1, color="C1", label="damped-sinusoid fit")
    env = result.fit.amplitude * np.exp(-result.fit.sigma_per_s * (t[m] - result.t_start_s))
    ax.plot(t[m], result.fit.offset + env, "--", lw=0.8, color="C1")
    ax.plot(t[m], result.fit.offset - env, "--", lw=0.8, color="C1")
    ld = result.logdec
    ax.plot(
        ld.peak_times_s,
        np.array(ld.peak_values) + result.fit.offset,
        "v",
        ms=3,
        color="C2",
        label=f"log decrement: {ld.n_peaks} peaks, zeta {ld.zeta:.4g}",
    )
    ax.set_title(
        f"Free vibration ({result.method}): wd = {result.wd_rad_s:.4g} rad/s, "
        f"wn = {result.wn_rad_s:.4g} rad/s, zeta = {result.zeta:.4g}"
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel(result.column or "signal")
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7, loc="upper right")
    f, amp, _ = amplitude_spectrum(t[m], x[m], pad_factor=16, detrend="constant")
    w = 2 * np.pi * f
    keep = w <= 4 * result.fft_wd_rad_s
    axf.plot(w[keep], amp[keep], lw=1)
    axf.axvline(
        result.fft_wd_rad_s, color="C3", lw=0.8, label=f"FFT peak {result.fft_wd_rad_s:.4g} rad/s"
    )
    axf.set_xlabel("frequency [rad/s]")
    axf.set_ylabel("amplitude")
    axf.grid(True, alpha=0.3)
    legend_off_data(axf, fontsize=7)
    return save(fig, path)


def plot_spectrum(result: SpectrumResult, path: str | Path, *, title: str | None = None) -> Path:
    """Amplitude spectrum with the dominant peaks and the suggested cutoff (Fig. 5.18)."""
    fig, ax = new_figure()
    ax.plot(result.freqs_hz, result.amplitude, lw=1, color="0.2")
    for f0, a0 in zip(result.peaks_hz, result.peak_amplitudes, strict=True):
        col = "C3" if f0 in result.high_peaks_hz else "C0"
        ax.plot([f0], [a0], "o", color=col, ms=4)
    avoid_points(ax, result.peaks_hz, result.peak_amplitudes, 3)
    request_labels(
        ax,
        [
            (f0, a0, f"{f0:.3g} Hz", "k")
            for f0, a0 in zip(result.peaks_hz, result.peak_amplitudes, strict=True)
        ],  # fmt: skip
    )
    if np.isfinite(result.suggested_cutoff_hz):
        ax.axvline(
            result.suggested_cutoff_hz,
            color="C3",
            ls="--",
            lw=0.8,
            label=f"suggested cutoff {result.suggested_cutoff_hz:.3g} Hz "
            f"({result.suggested_cutoff_rad_s:.3g} rad/s)",
        )
        legend_off_data(ax, fontsize=8)
    what = f"d/dt {result.column}" if result.differentiated else result.column
    ax.set_title(title or f"Amplitude spectrum of {what} ({source_label(result.source)})")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude")
    ax.set_xlim(0, result.sample_rate_hz / 2)
    ax.grid(True, alpha=0.3)
    return save(fig, path)


def plot_deadzone(
    logs: Sequence[LogData],
    result: DeadzoneResult,
    path: str | Path,
    *,
    position_col: str = "position_bits",
    u_col: str = "u_bits",
    title: str | None = None,
) -> Path:
    """Each step's position and (when logged) control input, with the stall marked."""
    fig, (ax, axu) = new_figure(2, 1, figsize=(8, 6), sharex=True)
    for i, (log, run) in enumerate(zip(logs, result.runs, strict=True)):
        col = f"C{i}"
        t = log.time_s - log.time_s[0]
        y = log[position_col]
        ax.plot(
            t, y - y[0], color=col, lw=1, label=f"{run.direction} step: {source_label(log.source)}"
        )
        ax.axvline(run.stall_from_s - log.time_s[0], color=col, ls=":", lw=0.8)
        if log.has(u_col):
            axu.plot(t, log[u_col], color=col, lw=1)
        axu.axhline(run.u_stall_bits, color=col, ls="--", lw=0.8)
    ax.set_title(
        title or f"Dead zone: up {result.up_bits:.3g} bits, down {result.down_bits:.3g} bits"
    )
    ax.set_ylabel("position change [BITS]")
    ax.grid(True, alpha=0.3)
    legend_off_data(ax, fontsize=7)
    axu.set_xlabel("time [s]")
    axu.set_ylabel("control input [bits]")
    axu.grid(True, alpha=0.3)
    return save(fig, path)
