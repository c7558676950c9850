"""The beam model of the dish, as the design layer sees it: one definition, in
:mod:`vsatctl.beam` (below the simulator, so the Monte-Carlo sweep reports losses in dB too)."""

from ..beam import C_M_S, BeamModel, beamwidth_3db_deg, pointing_loss_db, wavelength_m

__all__ = ["C_M_S", "BeamModel", "beamwidth_3db_deg", "pointing_loss_db", "wavelength_m"]
