"""Figure of the input shapers' robustness curves (residual vibration vs frequency error)."""

from __future__ import annotations

from pathlib import Path

from ..fileio import save_figure_atomic


def plot_shapers(specs, path: Path, dt_s: float = 0.01) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for sp in specs:
        sp.robustness(dt_s=dt_s).plot(ax)
    ax.axvspan(0.8, 1.2, color="0.9", zorder=0)
    ax.set_ylim(0, 60)
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(
        f"input shapers at {specs[0].freq_hz:.3g} Hz, zeta {specs[0].zeta:g} (T = {dt_s:g} s)"
    )
    fig.tight_layout()
    try:
        save_figure_atomic(fig, path)
    finally:
        plt.close(fig)
    return path
