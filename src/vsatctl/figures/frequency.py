"""Figures of the closed-loop frequency analysis: |T|, |S| and the Nyquist curve per elevation."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..fileio import save_figure_atomic


def plot_frequency(analysis, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(14, 4.2))
    for p in analysis.points:
        lab = f"{p.elevation_deg:g} deg"
        f = p.omega_rad_s / (2 * np.pi)
        a1.semilogx(f, 20 * np.log10(p.complementary), label=lab)
        a2.semilogx(f, 20 * np.log10(p.sensitivity), label=lab)
        a3.plot(p.open_loop.real, p.open_loop.imag, label=lab)
    a1.set_title("closed loop |T|")
    a2.set_title("sensitivity |S|")
    for ax in (a1, a2):
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("dB")
        ax.grid(True, which="both", alpha=0.3)
    a3.plot([-1], [0], "r+", markersize=12)
    a3.set_xlim(-3, 1)
    a3.set_ylim(-3, 1)
    a3.set_title("Nyquist L(jw)")
    a3.grid(True, alpha=0.3)
    a3.legend(fontsize=8)
    fig.suptitle(analysis.controller)
    fig.tight_layout()
    try:
        save_figure_atomic(fig, path)
    finally:
        plt.close(fig)
    return path
