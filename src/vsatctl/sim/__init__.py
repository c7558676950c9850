"""Closed-loop simulation of the elevation axis."""

from .engine import ClosedLoop, Simulator, simulate
from .result import SERIES, SimResult, StepMetrics
from .scenario import Scenario

__all__ = [
    "SERIES",
    "ClosedLoop",
    "Scenario",
    "SimResult",
    "Simulator",
    "StepMetrics",
    "simulate",
]
