"""Robust automatic design: specs in physical units (the beam model turns degrees into dB), the
evaluator of moves against them, and ``vsatctl tune`` (:mod:`.tune`, imported on use: it
needs optuna)."""

from ..beam import BeamModel, beamwidth_3db_deg, pointing_loss_db
from .specs import PhysicalSpecs, SpecEvaluation, evaluate_metrics, evaluate_series

__all__ = [
    "BeamModel",
    "PhysicalSpecs",
    "SpecEvaluation",
    "beamwidth_3db_deg",
    "evaluate_metrics",
    "evaluate_series",
    "pointing_loss_db",
]
