"""The PIL run's figure: the emulated firmware's position and command over the simulation's
(``vsatctl firmware pil --plot``)."""

from __future__ import annotations

from pathlib import Path

from ..fileio import save_figure_atomic
from .pil import PilResult


def plot_pil(res: PilResult, path: Path) -> None:
    """Position and command of the emulated firmware over the simulation's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    a.plot(res.time_s, res.sim_position_bits, label="simulate --fixed-point", lw=2.5, alpha=0.5)
    a.plot(res.time_s, res.position_bits, "--", label="firmware on simavr (PIL)")
    a.set_ylabel("position [BITS]")
    a.legend()
    b.plot(res.time_s, res.sim_u_applied_bits, lw=2.5, alpha=0.5, label="simulation")
    b.plot(res.time_s, res.u_applied_bits, "--", label="firmware")
    b.set_ylabel("u applied [PWM bits]")
    b.set_xlabel("time [s]")
    fig.suptitle(f"PIL: max |diff| {res.max_abs_diff_bits:g} BITS, CPU {res.cpu_load_pct:.2f} %")
    fig.tight_layout()
    try:
        save_figure_atomic(fig, path)
    finally:
        plt.close(fig)
