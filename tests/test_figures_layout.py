"""The figure-layout checks (vsatctl.figures.layout) catch what a reviewer objects to, and the
library's figures pass them; the degree axes agree with the kinematics."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import ElevationLinkage, load_profile
from vsatctl.figures import new_figure
from vsatctl.figures.degrees import BitsDegrees
from vsatctl.figures.layout import (
    ANCHOR_PX,
    collect_layout,
    finalize,
    layout_problems,
    legend_off_data,
    request_labels,
)


def _fig():
    fig, ax = new_figure(figsize=(6, 4))
    ax.plot(np.linspace(0, 10, 200), np.linspace(0, 10, 200), label="data")
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    return fig, ax


def test_a_clean_figure_has_no_problems():
    fig, ax = _fig()
    ax.annotate("here", (5, 5), xytext=(6, -10), textcoords="offset points")
    assert layout_problems(fig) == []


def test_a_label_far_from_its_point_is_reported():
    fig, ax = _fig()
    ax.annotate("far", (2, 8), xytext=(90, 0), textcoords="offset points")
    (p,) = layout_problems(fig)
    assert "'far'" in p and "px from its point" in p


def test_overlapping_text_boxes_are_reported():
    fig, ax = _fig()
    ax.text(2, 8, "first label")
    ax.text(2.3, 8.05, "second label")
    assert any("overlaps" in p for p in layout_problems(fig))


def test_a_label_outside_its_axes_is_reported():
    fig, ax = _fig()
    ax.text(9.5, 5, "runs past the right edge")
    assert any("not inside its axes" in p for p in layout_problems(fig))


def test_a_legend_over_the_data_is_reported_and_legend_off_data_moves_it():
    fig, ax = _fig()
    ax.legend(loc="center")  # on the diagonal line
    assert any("covers" in p for p in layout_problems(fig))
    fig, ax = _fig()
    ax.plot([0, 10], [10, 0])  # both diagonals: no free corner inside
    legend_off_data(ax)
    finalize(fig)
    assert layout_problems(fig) == []


def test_requested_labels_land_beside_their_markers_without_overlap():
    fig, ax = _fig()
    pts = [(5, 5), (5.2, 5.1), (5.1, 4.9), (1, 9)]  # a crowded cluster and a lone point
    for x, y in pts:
        ax.plot([x], [y], "s")
    request_labels(ax, [(x, y, f"p {x:g},{y:g}", "k") for x, y in pts], force=True)
    finalize(fig)
    assert len(ax.texts) == len(pts)
    assert layout_problems(fig) == []
    lone = next(t for t in ax.texts if t.get_text() == "p 1,9")
    bb = lone.get_window_extent()
    px, py = ax.transData.transform((1, 9))
    gap = np.hypot(max(bb.x0 - px, 0, px - bb.x1), max(bb.y0 - py, 0, py - bb.y1))
    assert gap <= ANCHOR_PX and lone.arrow_patch is None


@pytest.mark.parametrize(
    "plant, spec",
    [
        ("actuator", ("pi", {"kp": 2.4, "ki": 5.0})),
        ("actuator", ("pid-lpf", {})),
        ("flexible", ("pi-notch", {})),
        ("actuator", ("lead", {})),
    ],
)
def test_analyze_figures_pass_the_layout_checks(tmp_path, plant, spec):
    from vsatctl.analysis import DiscreteSpec, analyze_loop
    from vsatctl.control import ControllerSpec
    from vsatctl.figures.analysis import write_analysis_figures

    kind, kw = spec
    a = analyze_loop(plant, ControllerSpec(kind, **kw), discrete=DiscreteSpec(0.01))
    with collect_layout() as found:
        paths = write_analysis_figures(a, tmp_path)
    assert set(found) == {p.stem for p in paths}
    assert {k: v for k, v in found.items() if v} == {}


def test_response_figure_passes_the_layout_checks(tmp_path):
    from vsatctl.control import ControllerSpec, TrajectorySpec
    from vsatctl.figures.sim import write_results_figure
    from vsatctl.sim import Scenario, Simulator

    sim = Simulator()
    runs = [
        sim.run(Scenario(1000, 4000, ControllerSpec("pi", kp=2.4, ki=5.0), None, label="PI")),
        sim.run(
            Scenario(
                1000,
                4000,
                ControllerSpec("pi", kp=2.4, ki=5.0),
                TrajectorySpec(350, 350),
                label="PI + trapezoid",
            )  # fmt: skip
        ),
    ]
    with collect_layout() as found:
        write_results_figure(runs, tmp_path / "r.png")
    assert found == {"r": []}


_LK = ElevationLinkage(load_profile())
_BD = BitsDegrees(_LK)


@settings(max_examples=60, deadline=None)
@given(st.floats(*_LK.operating_range_deg))
def test_degree_axis_is_the_kinematics_and_inverts(el):
    # the secondary axis maps BITS to elevation as the linkage does (table of 3201 points,
    # linear between them: 6.5e-6 deg measured; 801 gave 1.05e-4 near 118 deg) and back
    b = float(_LK.bits_from_elevation(el))
    assert _BD.to_deg(b) == pytest.approx(el, abs=2e-5)
    assert _BD.to_bits(_BD.to_deg(b)) == pytest.approx(b, abs=1e-6)


def test_degree_slope_is_the_local_derivative():
    b = 2500.0
    h = 0.5
    num = (_LK.elevation_from_bits(b + h) - _LK.elevation_from_bits(b - h)) / (2 * h)
    assert _BD.deg_per_bit(b) == pytest.approx(float(num), rel=1e-3)


def test_degree_axis_only_from_a_matching_linkage():
    from vsatctl.control import ControllerSpec
    from vsatctl.figures.degrees import mapping_for
    from vsatctl.sim import Scenario, Simulator

    sc = Scenario(1000, 1400, ControllerSpec("pi", kp=2.4, ki=5.0), None, duration_s=3)
    assert mapping_for([Simulator().run(sc)]) is not None
    p = load_profile()
    d = p.to_dict()
    other = p.replace(linkage={**d["linkage"], "crank_m": 0.12})  # same name, other geometry
    assert mapping_for([Simulator(other).run(sc)]) is None


def test_a_histogram_of_equal_values_is_one_narrow_bar_on_the_right_side_of_zero():
    # every run of a sweep may end with no final error: one bar at 0, not a bar over
    # -0.5..0.5 deg (the integer-data bins) that puts a |value| axis below zero
    from vsatctl.figures.montecarlo import _hist

    fig, axes = new_figure(1, 1)
    ax = axes[0, 0] if np.ndim(axes) == 2 else (axes[0] if np.ndim(axes) else axes)
    _hist(ax, np.zeros(500), 0.1, "|final error|", "deg")
    (lo, hi), bars = ax.get_xlim(), ax.patches
    assert len(bars) == 1 and bars[0].get_x() == 0.0 and bars[0].get_width() == pytest.approx(2e-3)
    assert lo > -0.01 and hi >= 0.1  # the spec line in view, nothing far below zero
