"""Matplotlib figures (Agg backend, imported lazily so that the library loads without it)."""

from __future__ import annotations

from pathlib import Path

from ..fileio import save_figure_atomic


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(7.5, 4.5), **kw):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .layout import DPI

    fig, ax = plt.subplots(nrows, ncols, figsize=figsize, dpi=DPI, **kw)
    return fig, ax


def save(fig, path: str | Path) -> Path:
    """Lay the figure out (:func:`vsatctl.figures.layout.finalize`), check its layout when a
    check is collecting, save it (PNG or SVG by the extension) and close it."""
    import matplotlib.pyplot as plt

    from .layout import DPI, finalize, record

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(DPI)
    finalize(fig)
    record(path.stem, fig)
    try:
        save_figure_atomic(fig, path, dpi=DPI)
    finally:
        plt.close(fig)
    return path
