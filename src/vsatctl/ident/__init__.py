"""System identification from logged data (SPEC section 9).

* :mod:`~vsatctl.ident.io` -- CSV logs in and out, with errors naming file, line and column.
* :mod:`~vsatctl.ident.step` -- open-loop actuator step: c, a, Jeq, Beq (thesis 3.1).
* :mod:`~vsatctl.ident.modal` -- feedhorn free vibration: wd, wn, zeta (thesis 5.1.1).
* :mod:`~vsatctl.ident.deadzone` -- static-friction dead zone from closed-loop stalls (3.2.3).
* :mod:`~vsatctl.ident.spectrum` -- dominant spectral peaks for a low-pass cutoff (5.2.1).
* :mod:`~vsatctl.ident.synthetic` -- logs generated without hardware.
* :mod:`~vsatctl.ident.plausibility` -- identified values checked against the profile.
* :mod:`~vsatctl.ident.profile_write` -- a profile copy with the identified values.
"""

from . import synthetic
from .deadzone import DeadzoneResult, StallEstimate, identify_deadzone, stall_estimate
from .io import LogData, read_log, write_log
from .modal import (
    DampedSineFit,
    LogDecrement,
    ModeResult,
    fft_peak_rad_s,
    fit_damped_sinusoid,
    identify_mode,
    log_decrement,
)
from .plausibility import check_plausible, plausibility_problems, suggested_time_scale
from .profile_write import write_identified_profile
from .spectrum import SpectrumResult, amplitude_spectrum, analyse_spectrum, differentiate
from .step import (
    OpenLoopResult,
    StepFit,
    StepLog,
    fit_lsq,
    fit_thesis,
    identify_openloop,
    mass_damping,
    openloop_step_bits,
    step_from_log,
)

__all__ = [
    "DampedSineFit",
    "DeadzoneResult",
    "LogData",
    "LogDecrement",
    "ModeResult",
    "OpenLoopResult",
    "SpectrumResult",
    "StallEstimate",
    "StepFit",
    "StepLog",
    "amplitude_spectrum",
    "analyse_spectrum",
    "check_plausible",
    "differentiate",
    "fft_peak_rad_s",
    "fit_damped_sinusoid",
    "fit_lsq",
    "fit_thesis",
    "identify_deadzone",
    "identify_mode",
    "identify_openloop",
    "log_decrement",
    "mass_damping",
    "openloop_step_bits",
    "plausibility_problems",
    "read_log",
    "stall_estimate",
    "step_from_log",
    "suggested_time_scale",
    "synthetic",
    "write_identified_profile",
    "write_log",
]
