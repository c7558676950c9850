"""Beam model: half-power beamwidth theta_3dB = k lambda / D and pointing loss 12 (theta /
theta_3dB)^2 dB (issue 15 item 1), and the profile's [specs] section."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vsatctl.beam import (
    C_M_S,
    BeamModel,
    beamwidth_3db_deg,
    pointing_loss_db,
    wavelength_m,
)
from vsatctl.errors import ProfileError, VsatctlError
from vsatctl.profile import load_profile

REL = 1e-9  # the formulas are closed form: only float rounding separates the values

# Hand-computed (c = 299 792 458 m/s exact; lambda = c / f; theta = 70 lambda / 1.2 m).
BEAMWIDTH_ROWS = [
    # f [GHz], lambda [m], theta_3dB [deg]
    (14.0, 0.021413747, 1.2491352416666666),
    (14.25, 0.021038067228070174, 1.2272205883040936),
    (14.5, 0.020675341931034482, 1.2060616126436783),
    (12.75, 0.023513133960784315, 1.371599481045752),
    (10.7, 0.028017986728971964, 1.6343825591900314),
]


@pytest.mark.parametrize(("f_ghz", "lam_m", "theta_deg"), BEAMWIDTH_ROWS, ids=lambda v: f"{v}")
def test_beamwidth_of_the_1_2_m_dish_matches_the_hand_computed_rule(f_ghz, lam_m, theta_deg):
    assert wavelength_m(f_ghz) == pytest.approx(lam_m, rel=REL)
    assert beamwidth_3db_deg(f_ghz, 1.2) == pytest.approx(theta_deg, rel=REL)


def test_loss_is_3_db_at_half_the_beamwidth_and_hand_values_at_the_spec_limits():
    bw = 1.2060616126436783  # 14.5 GHz, 1.2 m (row above)
    # the half-power point: 12 * (1/2)^2 = 3 dB by construction of the 12 dB coefficient
    assert pointing_loss_db(bw / 2, bw) == pytest.approx(3.0, rel=REL)
    # 12 (0.1 / 1.20606)^2 = 0.0825 dB; 0.2 deg: 0.330 dB; 0.5 deg: 2.062 dB (hand-computed)
    for err, db in (
        (0.1, 0.08249777901325556),
        (0.2, 0.3299911160530222),
        (0.5, 2.062444475331388),
    ):
        assert pointing_loss_db(err, bw) == pytest.approx(db, rel=REL)


def test_the_loss_has_no_sign_is_zero_on_target_and_keeps_not_reached():
    bw = 1.2
    assert pointing_loss_db(-0.3, bw) == pointing_loss_db(0.3, bw) > 0
    assert pointing_loss_db(0.0, bw) == 0.0
    assert math.isnan(pointing_loss_db(math.nan, bw))
    v = pointing_loss_db(np.array([-0.2, 0.0, 0.2]), bw)
    assert isinstance(v, np.ndarray) and v.shape == (3,)
    assert [pointing_loss_db(e, bw) for e in (-0.2, 0.0, 0.2)] == pytest.approx(v.tolist())
    assert isinstance(pointing_loss_db(0.1, bw), float)


@pytest.mark.parametrize(
    ("call", "text"),
    [
        (lambda: wavelength_m(0.0), "frequency_ghz must be > 0"),
        (lambda: wavelength_m(math.nan), "frequency_ghz must be a finite number"),
        (lambda: beamwidth_3db_deg(14.0, -1.2), "diameter_m must be > 0"),
        (lambda: beamwidth_3db_deg(14.0, 1.2, factor_deg=0), "factor_deg must be a number > 0"),
        (lambda: pointing_loss_db(math.inf, 1.2), "error_deg must be finite"),
        (lambda: pointing_loss_db(0.1, 0.0), "beamwidth_deg must be > 0"),
    ],
)
def test_bad_input_is_a_clear_error(call, text):
    with pytest.raises(VsatctlError, match=text):
        call()


def test_the_profile_beam_uses_the_top_of_the_tx_band_and_follows_overrides():
    b = BeamModel.from_profile()
    assert b.tx_freq_ghz == (14.0, 14.5) and b.rx_freq_ghz == (10.7, 12.75)
    assert b.tx_beamwidth_deg == pytest.approx(BEAMWIDTH_ROWS[2][2], rel=REL)
    assert b.rx_beamwidth_deg == pytest.approx(BEAMWIDTH_ROWS[3][2], rel=REL)
    assert b.loss_db(0.2) > b.loss_rx_db(0.2)  # the Tx beam is narrower: the worst case
    big = BeamModel.from_profile(load_profile().replace(specs={"dish_diameter_m": 2.4}))
    assert big.tx_beamwidth_deg == pytest.approx(b.tx_beamwidth_deg / 2, rel=REL)
    assert big.loss_db(0.1) == pytest.approx(4 * b.loss_db(0.1), rel=REL)


def test_profile_specs_section_is_validated():
    with pytest.raises(ProfileError, match="tx_freq_low_ghz"):
        load_profile().replace(specs={"tx_freq_low_ghz": 15.0})
    with pytest.raises(ProfileError, match="transmit_error_deg"):
        load_profile().replace(specs={"transmit_error_deg": 0.6})
    with pytest.raises(ProfileError, match="specs.final_error_max_deg"):
        load_profile().replace(specs={"final_error_max_deg": -0.1})


@given(
    f=st.floats(1.0, 100.0),
    d=st.floats(0.3, 10.0),
    e1=st.floats(0.0, 5.0),
    e2=st.floats(0.0, 5.0),
)
def test_beamwidth_scales_as_one_over_f_d_and_loss_grows_with_the_error(f, d, e1, e2):
    bw = beamwidth_3db_deg(f, d)
    assert bw == pytest.approx(70.0 * C_M_S / (f * 1e9) / d, rel=REL)
    assert beamwidth_3db_deg(2 * f, d) == pytest.approx(bw / 2, rel=REL)
    lo, hi = sorted((e1, e2))
    assert pointing_loss_db(lo, bw) <= pointing_loss_db(hi, bw)
