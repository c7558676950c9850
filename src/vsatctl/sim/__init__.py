"""Closed-loop simulation of the elevation axis."""

from .run.engine import ClosedLoop, Simulator, simulate
from .run.result import SERIES, SimResult, StepMetrics
from .run.scenario import Scenario

__all__ = [
    "SERIES",
    "ClosedLoop",
    "Scenario",
    "SimResult",
    "Simulator",
    "StepMetrics",
    "simulate",
]
