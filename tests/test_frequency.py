"""Closed-loop frequency analysis per elevation (issue 14 item 6)."""

import json
import math

import pytest

from vsatctl import load_profile
from vsatctl._lazy import control
from vsatctl.analysis.frequency import analyze_frequency, elevation_plant
from vsatctl.analysis.lti import CONTROLLER_KINDS
from vsatctl.cli.main import main
from vsatctl.control import ControllerSpec
from vsatctl.errors import ConfigError
from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant import make_plant


def test_linkage_plant_at_xm0_reproduces_the_linearised_k1_k3():
    # SPEC 5.2: K1, K3 at xm0 = 0.0826 m (arc approximation there; 1 % tolerance)
    prof = load_profile()
    c = make_plant("linearized", prof).coefficients()
    el = float(ElevationLinkage(prof).elevation_deg(0.0826))
    ep = elevation_plant(el, prof)
    assert ep.mass_kg == pytest.approx(c.k1_kg, rel=1e-3)
    assert ep.stiffness_n_per_m == pytest.approx(c.k3_n_per_m, rel=0.01)
    assert ep.stiffness_n_per_m < 0  # unstable real root with the profile's Mm, Ra (SPEC 5.2)


def test_actuator_plant_is_c_a_over_s_s_plus_a():
    tf = elevation_plant(45.0, plant="actuator").tf
    num, den = tf.num[0][0], tf.den[0][0]
    assert num[-1] / den[0] == pytest.approx(30.0, rel=2e-3)  # c a = 1.5 * 20
    assert den[1] / den[0] == pytest.approx(20.0, rel=1e-9)


def test_pi_figures_match_python_control_on_the_ideal_loop():
    # no delay, actuator plant: margins as python-control's stability_margins on C G
    a = analyze_frequency(ControllerSpec("pi", kp=2.4, ki=5), plant="actuator",
                          delay_pade_order=None, elevations_deg=[45])  # fmt: skip
    p = a.points[0]
    loop = control.tf([2.4, 5], [1, 0]) * control.tf([30], [1, 20, 0])
    gm, pm, *_ = control.stability_margins(loop)
    assert p.phase_margin_deg == pytest.approx(pm, rel=1e-6)
    assert math.isinf(p.gain_margin_db) or p.gain_margin_db == pytest.approx(20 * math.log10(gm))
    assert p.ms >= 1.0 and p.mt >= 1.0 and p.stable
    # the bandwidth is the -3 dB point of T = L/(1+L) itself (T(0) = 1 for the type-2 loop),
    # found to 1e-9, not the next point of the frequency grid
    t = control.feedback(loop, 1)
    assert abs(t(2j * math.pi * p.bandwidth_hz)) == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_the_one_period_delay_costs_phase():
    with_d = analyze_frequency("pi", elevations_deg=[45]).points[0]
    without = analyze_frequency("pi", elevations_deg=[45], delay_pade_order=None).points[0]
    assert with_d.phase_margin_deg < without.phase_margin_deg
    assert with_d.ms > without.ms


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
def test_every_controller_kind(kind):
    a = analyze_frequency(kind, elevations_deg=[15, 115])
    for p in a.points:
        assert p.ms >= 1.0 and math.isfinite(p.mt)


def test_elevation_matters_most_near_the_top():
    pts = analyze_frequency("pi", elevations_deg=[45, 115]).points
    assert pts[1].plant.mass_kg > pts[0].plant.mass_kg  # transmission angle 26 deg at the top
    assert pts[1].ms > pts[0].ms


def test_cli_json_contract_and_plot(tmp_path, capsys):
    f = tmp_path / "freq.png"
    code = main(["analyze", "pi", "--kp", "2.4", "--ki", "5", "--frequency",
                 "--elevations", "15,45,90,115", "--json", "--plot", str(f)])  # fmt: skip
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert [e["elevation_deg"] for e in d["elevations"]] == [15, 45, 90, 115]
    for e in d["elevations"]:
        for k in ("bandwidth_hz", "ms", "mt", "gain_margin_db", "phase_margin_deg"):
            assert isinstance(e[k], float)
    assert f.stat().st_size > 0


def test_cli_table_and_errors(capsys):
    assert main(["analyze", "pid", "--frequency"]) == 0
    assert "115" in capsys.readouterr().out
    assert main(["analyze", "pi", "--elevations", "20"]) == 2
    assert main(["analyze", "pi", "--frequency", "--elevations", "150"]) == 2
    assert "elevation" in capsys.readouterr().err
    with pytest.raises(ConfigError):
        analyze_frequency("pi", plant="nonlinear")


def test_frequency_refuses_options_it_would_ignore(capsys):
    assert main(["analyze", "pi", "--frequency", "--discrete"]) == 2
    assert "--frequency takes no" in capsys.readouterr().err
    assert main(["analyze", "pi", "--frequency", "--elevations", ""]) == 2
