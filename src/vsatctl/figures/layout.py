"""Figure layout: value labels placed with the renderer's real text extents, legends moved off
the data, and the checks a reviewer would make, measured on the drawn figure.

:func:`finalize` lays a figure out (``tight_layout``) and then places the labels requested with
:func:`request_labels`, so that their pixel geometry is the saved one.  :func:`layout_problems`
lists what a reader would object to: two text boxes (labels, notes, legends) overlapping, a label
outside its axes, a value label far from its marker (a label with a leader arrow may sit
further), a legend covering plotted data.
"""

from __future__ import annotations

from collections.abc import Iterable
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np

#: a value label's box must come within this many pixels of its marker (at the saved dpi)
ANCHOR_PX = 14.0
#: ... or, with a leader line, within this many
ARROW_PX = 150.0
DPI = 120  # figures are drawn and saved at this dpi, so checks measure the saved pixels

_LABEL_GID = "vsat-label"
_collector: ContextVar[dict | None] = ContextVar("vsat_layout_collector", default=None)


@dataclass
class LabelRequest:
    x: float
    y: float
    text: str
    color: str
    force: bool  # label even when no free place is found (with a leader arrow)


# --- label placement ---------------------------------------------------------------------------
def request_labels(ax, items: Iterable[tuple[float, float, str, str]], *, force: bool = False):
    """Ask for value labels ``(x, y, text, colour)`` beside points of ``ax``; they are placed
    by :func:`finalize` (first come, first served: request the important ones first)."""
    reqs = ax.__dict__.setdefault("_vsat_label_requests", [])
    reqs.extend(LabelRequest(float(x), float(y), t, c, force) for x, y, t, c in items)


def avoid_points(ax, xs, ys, radius_pt: float = 5.0):
    """Markers that labels must not cover (``radius_pt`` around each)."""
    pts = ax.__dict__.setdefault("_vsat_avoid", [])
    pts.extend((float(x), float(y), radius_pt) for x, y in zip(xs, ys, strict=True))


# offsets in points (dx, dy, ha, va): around the marker first, then further out with an arrow
_NEAR = [
    (6, 5, "left", "bottom"),
    (6, -5, "left", "top"),
    (-6, 5, "right", "bottom"),
    (-6, -5, "right", "top"),
    (0, 8, "center", "bottom"),
    (0, -8, "center", "top"),
    (8, 0, "left", "center"),
    (-8, 0, "right", "center"),
]
_FAR = [
    (dx * k, dy * k, ha, va)
    for k in (2.5, 4, 6, 8.5)
    for dx, dy, ha, va in (
        (6, 8, "left", "bottom"),
        (-6, 8, "right", "bottom"),
        (6, -8, "left", "top"),
        (-6, -8, "right", "top"),
        (0, 10, "center", "bottom"),
        (0, -10, "center", "top"),
        (10, 0, "left", "center"),
        (-10, 0, "right", "center"),
        (10, 5, "left", "bottom"),
        (-10, 5, "right", "bottom"),
    )
]


def _overlap(a, b) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return w * h if w > 0 and h > 0 else 0.0


def _box(bb) -> tuple[float, float, float, float]:
    return (bb.x0, bb.y0, bb.x1, bb.y1)


def _text_box(t, renderer) -> tuple[float, float, float, float]:
    """The box of a text's words (an annotation's leader line excluded)."""
    from matplotlib.text import Annotation, Text

    if isinstance(t, Annotation):
        t.update_positions(renderer)
    return _box(Text.get_window_extent(t, renderer))


def _place(ax, renderer, taken: list, extra=()) -> None:
    """Place the labels requested for ``ax`` clear of ``taken`` (appending their boxes) and of
    ``extra`` boxes."""
    reqs = ax.__dict__.get("_vsat_label_requests", [])
    if not reqs:
        return
    axbox = _box(ax.get_window_extent(renderer))
    px_per_pt = ax.figure.dpi / 72.0
    markers = []
    for x, y, r in ax.__dict__.get("_vsat_avoid", []):
        px, py = ax.transData.transform((x, y))
        rp = r * px_per_pt
        markers.append(((px, py), (px - rp, py - rp, px + rp, py + rp)))
    x0, x1 = sorted(ax.get_xlim())
    y0, y1 = sorted(ax.get_ylim())
    for rq in reqs:
        if not (x0 <= rq.x <= x1 and y0 <= rq.y <= y1):
            continue
        anchor = ax.transData.transform((rq.x, rq.y))
        others = (
            taken
            + list(extra)
            + [b for c, b in markers if abs(c[0] - anchor[0]) > 1 or abs(c[1] - anchor[1]) > 1]
        )

        def make(arrow: bool, rq=rq):
            return ax.annotate(
                rq.text,
                (rq.x, rq.y),
                xytext=(0, 0),
                textcoords="offset points",
                fontsize=7.5,
                color=rq.color,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
                annotation_clip=False,
                gid=_LABEL_GID,
                arrowprops=(
                    {"arrowstyle": "-", "color": rq.color, "lw": 0.6, "shrinkA": 0, "shrinkB": 3}
                    if arrow
                    else None
                ),
            )

        best = None
        for far, cands in ((False, _NEAR), (True, _FAR)):
            ann = make(far)
            for dx, dy, ha, va in cands:
                ann.set_position((dx, dy))
                ann.set_ha(ha)
                ann.set_va(va)
                bb = _text_box(ann, renderer)
                inside = (
                    bb[0] >= axbox[0] + 1
                    and bb[1] >= axbox[1] + 1
                    and bb[2] <= axbox[2] - 1
                    and bb[3] <= axbox[3] - 1
                )
                cost = sum(_overlap(bb, o) for o in others) + (0 if inside else 1e9)
                if best is None or cost < best[0]:
                    best = (cost, dx, dy, ha, va, far, bb)
                if cost == 0:
                    break
            ann.remove()
            if best[0] == 0:
                break
        cost, dx, dy, ha, va, far, bb = best
        if cost > 0 and not rq.force:
            continue  # no free place: leave it unlabelled rather than overprint
        ann = make(far)
        ann.set_position((dx, dy))
        ann.set_ha(ha)
        ann.set_va(va)
        taken.append(bb)


def all_axes(fig) -> list:
    """The figure's axes and their insets."""
    out = []

    def add(a):
        out.append(a)
        for c in getattr(a, "child_axes", []):
            if hasattr(c, "texts"):
                add(c)

    for a in fig.axes:
        add(a)
    return out


def _children(ax) -> list:
    return [c for c in getattr(ax, "child_axes", []) if hasattr(c, "texts") and c.get_visible()]


def _insets(ax, renderer) -> list:
    """Boxes of the insets of ``ax`` with their ticks and title (not their labels)."""
    out = []
    for c in _children(ax):
        parts = [c.get_window_extent(renderer), c.xaxis.get_tightbbox(renderer),
                 c.yaxis.get_tightbbox(renderer), c.title.get_window_extent(renderer)]  # fmt: skip
        b = [_box(p) for p in parts if p is not None]
        out.append((min(x[0] for x in b), min(x[1] for x in b),
                    max(x[2] for x in b), max(x[3] for x in b)))  # fmt: skip
    return out


def finalize(fig) -> None:
    """Lay the figure out, then (re)place every requested value label."""
    for ax in all_axes(fig):
        for t in [t for t in ax.texts if t.get_gid() == _LABEL_GID]:
            t.remove()
    fig.tight_layout()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    if _move_covering_legends(fig, renderer):
        fig.tight_layout()
        fig.canvas.draw()
    axes = all_axes(fig)
    taken = []  # every text box and legend of the figure: labels avoid all of them
    for ax in axes:
        taken += [_text_box(t, renderer) for t in ax.texts if t.get_visible()]
        leg = ax.get_legend()
        if leg is not None:
            taken.append(_box(leg.get_window_extent(renderer)))
    for ax in axes:  # parents before their insets; a parent's labels also avoid its insets
        _place(ax, renderer, taken, _insets(ax, renderer))


# --- legends -----------------------------------------------------------------------------------
def legend_off_data(ax, **kw):
    """A legend where it covers no data: matplotlib's 'best' place if that is free once the
    figure is laid out (checked by :func:`finalize`), otherwise outside the axes on the right."""
    kw.setdefault("fontsize", 7.5)
    leg = ax.legend(loc=kw.pop("loc", "best"), **kw)
    ax.__dict__["_vsat_legend_kw"] = kw
    return leg


def _move_covering_legends(fig, renderer) -> bool:
    moved = False
    for ax in fig.axes:
        kw = ax.__dict__.get("_vsat_legend_kw")
        leg = ax.get_legend()
        if kw is None or leg is None or getattr(leg, "_vsat_outside", False):
            continue
        if _legend_covered_points(ax, leg, renderer):
            twin_right = any(a is not ax and a.yaxis.get_label_position() == "right"
                             for a in _twins(ax))  # fmt: skip
            leg.remove()
            if twin_right or _has_right_axis(ax):
                new = ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, **kw)
            else:
                new = ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, **kw)
            new._vsat_outside = True
            moved = True
    return moved


def _has_right_axis(ax) -> bool:
    return any(getattr(c, "_orientation", "") == "y" for c in ax.child_axes) or any(
        type(c).__name__ == "SecondaryAxis" for c in ax.child_axes
    )


def _twins(ax):
    pos = ax.get_position().bounds
    return [a for a in ax.figure.axes if np.allclose(a.get_position().bounds, pos)]


def _data_points_px(ax, step_px: float = 3.0) -> np.ndarray:
    """Display coordinates of the plotted data of ``ax`` and its twins, lines densified so that
    a segment crossing a box is seen even between its vertices."""
    out = []
    for a in _twins(ax):
        for ln in a.lines:
            if not ln.get_visible() or ln.get_transform() != a.transData:
                continue
            xy = np.column_stack([ln.get_xdata(orig=False), ln.get_ydata(orig=False)])
            xy = xy[np.all(np.isfinite(xy.astype(float)), axis=1)].astype(float)
            if not len(xy):
                continue
            d = a.transData.transform(xy)
            if ln.get_linestyle() not in ("None", "none", "", " ") and len(d) > 1:
                seg = np.hypot(*np.diff(d, axis=0).T)
                s = np.concatenate([[0.0], np.cumsum(seg)])
                if s[-1] > 0:
                    n = int(min(s[-1] / step_px, 20000)) + 2
                    q = np.linspace(0, s[-1], n)
                    d = np.column_stack([np.interp(q, s, d[:, 0]), np.interp(q, s, d[:, 1])])
            out.append(d)
        for col in a.collections:
            offs = col.get_offsets()
            if len(offs) and col.get_offset_transform() == a.transData:
                out.append(a.transData.transform(np.asarray(offs, float)))
    if not out:
        return np.zeros((0, 2))
    pts = np.concatenate(out)
    box = ax.get_window_extent()
    keep = (pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0)
    return pts[keep & (pts[:, 1] <= box.y1)]


def _legend_covered_points(ax, leg, renderer) -> int:
    bb = leg.get_window_extent(renderer)
    pts = _data_points_px(ax)
    inside = (pts[:, 0] > bb.x0) & (pts[:, 0] < bb.x1) & (pts[:, 1] > bb.y0) & (pts[:, 1] < bb.y1)
    return int(np.count_nonzero(inside))


# --- checks ------------------------------------------------------------------------------------
def _name(t) -> str:
    s = t.get_text() if hasattr(t, "get_text") else "legend"
    return repr(s.replace("\n", " ")[:40])


def layout_problems(fig) -> list[str]:
    """What a reviewer would object to in the drawn figure (empty list: nothing)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    probs: list[str] = []
    figbox = (0, 0, fig.bbox.width, fig.bbox.height)
    boxes = []  # (name, box, axes)
    for ax in all_axes(fig):
        if not ax.get_visible():
            continue
        axbox = _box(ax.get_window_extent(r))
        boxes += [("inset", b, c) for b, c in zip(_insets(ax, r), _children(ax), strict=True)]
        for t in ax.texts:
            if not t.get_visible() or not t.get_text().strip():
                continue
            bb = _text_box(t, r)
            boxes.append((_name(t), bb, ax))
            if not (
                bb[0] >= axbox[0] - 1
                and bb[1] >= axbox[1] - 1
                and bb[2] <= axbox[2] + 1
                and bb[3] <= axbox[3] + 1
            ):
                probs.append(f"text {_name(t)} is not inside its axes")
            if hasattr(t, "xy") and t.xycoords == "data":
                ax_x, ax_y = ax.transData.transform(t.xy)
                gap = np.hypot(
                    max(bb[0] - ax_x, 0, ax_x - bb[2]), max(bb[1] - ax_y, 0, ax_y - bb[3])
                )
                limit = ARROW_PX if t.arrow_patch is not None else ANCHOR_PX
                if gap > limit:
                    probs.append(f"label {_name(t)} is {gap:.0f} px from its point")
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            bb = _box(leg.get_window_extent(r))
            boxes.append((f"legend of {ax.get_title()[:30]!r}", bb, ax))
            n = _legend_covered_points(ax, leg, r)
            if n:
                probs.append(f"legend of axes {ax.get_title()[:30]!r} covers {n} data points")
        for t in (ax.title, ax.xaxis.label, ax.yaxis.label):
            if t.get_visible() and t.get_text().strip():
                bb = _box(t.get_window_extent(r))
                if _overlap(bb, figbox) < (bb[2] - bb[0]) * (bb[3] - bb[1]) - 1:
                    probs.append(f"{_name(t)} is cut by the figure edge")
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (ni, bi, ai), (nj, bj, aj) = boxes[i], boxes[j]
            if (ni == "inset" and aj is ai) or (nj == "inset" and ai is aj):
                continue  # an inset and its own labels
            if _overlap(bi, bj) > 1.0:
                probs.append(f"{boxes[i][0]} overlaps {boxes[j][0]}")
    return probs


@contextmanager
def collect_layout():
    """Within the block, every figure written by :func:`vsatctl.figures.save` is checked and
    its problems are recorded in the yielded dict (file stem -> problems)."""
    found: dict[str, list[str]] = {}
    token = _collector.set(found)
    try:
        yield found
    finally:
        _collector.reset(token)


def record(name: str, fig) -> None:
    found = _collector.get()
    if found is not None:
        found[name] = layout_problems(fig)
