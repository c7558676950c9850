"""Loop building and LTI stability analysis on python-control (SPEC 8, thesis ch. 4, 5.1.2, 5.2.2).

A loop is a plant G(s) (BITS/bits: the profile's actuator, flexible or linearised model, or a
given transfer function) under unity feedback with a controller C(s) (P, lead, PI, PID,
PID + LPF, PI + notch, notch only).  :func:`analyze_loop` returns a frozen
:class:`LoopAnalysis`: open- and closed-loop transfer functions, closed-loop eigenvalues with
time constants, zeta and beta, the BIBO verdict, system type and final-value steady-state
errors, step characteristics, gain and phase margins, optionally the effect of a Pade delay of
one period and the discrete closed loop with plant and controller each discretised by a chosen
method.  python-control does the maths (feedback, poles, zeros, minreal, step_info,
stability_margins, pade, sample_system); this module chooses, checks and packages.

The pieces live beside it: :mod:`.transfer` (coefficients, text, parsing), :mod:`.resolve`
(plant and controller), :mod:`.characteristics` (eigenvalues, step, margins, steady state) and
:mod:`.discrete` (the one-period delay and the sampled loop); this module imports the names
the rest of vsatctl takes from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._lazy import control
from ..control import ControllerSpec  # noqa: F401  (the doctest of analyze_loop uses it)
from ..errors import ConfigError
from ..profile import Profile, load_profile
from .characteristics import (
    Eigenvalue,
    Margins,
    SteadyState,
    StepCharacteristics,
    _check_step_args,
    _stable,
    conjugate_groups,
    eigenvalues,
    margins,
    steady_state,
    step_characteristics,
)
from .discrete import (
    DelayEffect,
    DiscreteLoop,
    DiscreteSpec,
    delay_effect,
    discrete_closed_loop,
    discrete_loop,
    discretize_tf,
    pade_delay,
)
from .resolve import (
    CONTROLLER_KINDS,
    DEFAULT_PERIOD_S,
    PLANT_KINDS,
    LoopController,
    LoopPlant,
    resolve_controller,
    resolve_plant,
)
from .transfer import (
    _minreal,
    _pairs,
    _quiet,
    _sorted_roots,
    format_complex,
    format_factored,
    format_tf,
    is_proper,
    parse_tf,
    tf_coefficients,
    tf_to_dict,
)

__all__ = [
    "CONTROLLER_KINDS",
    "DEFAULT_PERIOD_S",
    "PLANT_KINDS",
    "DelayEffect",
    "DiscreteLoop",
    "DiscreteSpec",
    "Eigenvalue",
    "LoopAnalysis",
    "LoopController",
    "LoopPlant",
    "Margins",
    "SteadyState",
    "StepCharacteristics",
    "analyze_loop",
    "build_loop",
    "closed_loop_poles",
    "conjugate_groups",
    "discrete_closed_loop",
    "discretize_tf",
    "eigenvalues",
    "format_complex",
    "format_factored",
    "format_tf",
    "margins",
    "pade_delay",
    "parse_tf",
    "resolve_controller",
    "resolve_plant",
    "steady_state",
    "step_characteristics",
    "tf_coefficients",
]


# --- the loop ----------------------------------------------------------------------------------
def _cancelled(full, reduced) -> np.ndarray:
    """Poles of ``full`` that ``reduced`` no longer has (exact pole-zero cancellations): the
    roots of den_full / den_reduced (a polynomial division, robust to repeated roots)."""
    _, d_full = tf_coefficients(full)
    _, d_red = tf_coefficients(reduced)
    if len(d_full) <= len(d_red):
        return np.zeros(0, dtype=complex)
    q, _ = np.polydiv(d_full, d_red)
    return _sorted_roots(np.roots(q))


def build_loop(plant_tf, controller_tf):
    """(open loop L = C G with exact cancellations removed, closed loop L / (1 + L),
    cancelled poles)."""
    full = controller_tf * plant_tf
    if not is_proper(full):
        raise ConfigError(
            "the loop C(s) G(s) is improper (more zeros than poles); use a strictly proper "
            "plant or a filtered derivative (pid-lpf)"
        )
    ol = _minreal(full)
    with _quiet():
        cl = control.feedback(ol, 1)
    return ol, cl, _cancelled(full, ol)


@dataclass(frozen=True)
class LoopAnalysis:
    """Everything :func:`analyze_loop` computes for one plant and controller (unity feedback,
    continuous unless noted; transfer functions in BITS/bits).

    Parameters
    ----------
    plant : LoopPlant
        The plant: its label and G(s).
    controller : LoopController
        The controller: its label, C(s) and spec.
    dt_s : float
        The controller period T [s] (of the delay and discrete analyses).
    open_loop : control.TransferFunction
        L(s) = C(s) G(s) (exact pole-zero cancellations removed).
    closed_loop : control.TransferFunction
        L / (1 + L).
    eigenvalues : tuple of Eigenvalue
        The closed-loop poles with their time constants [s], natural frequencies [rad/s],
        damping ratios and angles [deg].
    zeros : tuple of complex
        The closed-loop zeros [rad/s].
    cancelled_poles : tuple of complex
        Open-loop poles cancelled exactly by zeros of C(s) G(s) (still internal modes).
    stable : bool
        BIBO stable: every closed-loop pole in the left half-plane.
    internally_stable : bool
        Stable, and no cancelled pole is unstable.
    steady_state : SteadyState
        System type and the final-value step and ramp errors.
    step : StepCharacteristics
        Unit-step overshoot [%], rise and settling times [s], peak and final value.
    margins : Margins
        Gain [dB] and phase [deg] margins, crossovers [rad/s], delay margin [s].
    delay : DelayEffect, optional
        The loop with a Pade approximation of a one-period delay (``delay_pade_order``).
    discrete : DiscreteLoop, optional
        The sampled loop (``discrete``).
    notes : tuple of str, optional
        Remarks (e.g. a pole-zero cancellation).
    """

    plant: LoopPlant
    controller: LoopController
    dt_s: float
    open_loop: Any
    closed_loop: Any
    eigenvalues: tuple[Eigenvalue, ...]
    zeros: tuple[complex, ...]
    cancelled_poles: tuple[complex, ...]
    stable: bool
    internally_stable: bool
    steady_state: SteadyState
    step: StepCharacteristics
    margins: Margins
    delay: DelayEffect | None = None
    discrete: DiscreteLoop | None = None
    notes: tuple[str, ...] = field(default=())

    def __repr__(self) -> str:
        m, st = self.margins, self.step
        stable = "stable" if self.stable else "UNSTABLE"
        if self.stable and not self.internally_stable:
            stable = "internally unstable"
        gm = "inf" if not math.isfinite(m.gain_margin_db) else f"{m.gain_margin_db:.1f}"
        pm = "inf" if not math.isfinite(m.phase_margin_deg) else f"{m.phase_margin_deg:.1f}"
        os_ = "n/a" if not math.isfinite(st.overshoot_pct) else f"{st.overshoot_pct:.1f}"
        ts = "n/a" if not math.isfinite(st.settling_time_s) else f"{st.settling_time_s:.3g}"
        return (
            f"<LoopAnalysis {self.plant.label} + {self.controller.label}: {stable}, "
            f"{len(self.eigenvalues)} poles, type {self.system_type}, GM {gm} dB, PM {pm} deg, "
            f"step OS {os_} %, settling {ts} s (+-{100 * st.settling_band:g} %)>"
        )

    @property
    def poles(self) -> np.ndarray:
        """The closed-loop poles [rad/s] (complex array, sorted)."""
        return np.array([e.value for e in self.eigenvalues])

    @property
    def system_type(self) -> int:
        """The number of open-loop integrators (poles at s = 0)."""
        return self.steady_state.system_type

    @property
    def verdict(self) -> str:
        """The stability verdict in one sentence (naming any offending pole)."""
        if self.stable:
            text = "BIBO stable: every closed-loop pole is in the left half-plane"
        else:
            bad = [format_complex(p, 4) for p in self.poles if p.real >= -1e-9 * max(1, abs(p))]
            text = "not BIBO stable: closed-loop pole(s) on or right of the imaginary axis: " + (
                ", ".join(bad)
            )
        if self.stable and not self.internally_stable:
            text += "; an unstable open-loop pole is cancelled (internally unstable)"
        return text

    def to_dict(self) -> dict:
        """JSON-ready: plant, controller, loops (coefficients and factored text), poles,
        eigenvalues, zeros, stability, steady state, step, margins and, when computed, the delay
        and discrete analyses and the notes.

        Returns
        -------
        dict
        """
        d: dict[str, Any] = {
            "plant": self.plant.to_dict(),
            "controller": self.controller.to_dict(),
            "dt_s": self.dt_s,
            "open_loop": {**tf_to_dict(self.open_loop), "text": format_factored(self.open_loop)},
            "closed_loop": {
                **tf_to_dict(self.closed_loop),
                "text": format_factored(self.closed_loop),
            },
            "poles": _pairs(self.poles),
            "eigenvalues": [e.to_dict() for e in self.eigenvalues],
            "zeros": _pairs(self.zeros),
            "cancelled_poles": _pairs(self.cancelled_poles),
            "stable": self.stable,
            "internally_stable": self.internally_stable,
            "verdict": self.verdict,
            "system_type": self.system_type,
            "steady_state": self.steady_state.to_dict(),
            "step": self.step.to_dict(),
            "margins": self.margins.to_dict(),
        }
        if self.delay is not None:
            d["delay"] = self.delay.to_dict()
        if self.discrete is not None:
            d["discrete_poles"] = _pairs(self.discrete.poles)
            d["discrete_stable"] = self.discrete.stable
            d["discrete"] = self.discrete.to_dict()
        if self.notes:
            d["notes"] = list(self.notes)
        return d


def analyze_loop(
    plant: Any = "actuator",
    controller: Any = "pi",
    *,
    profile: Profile | None = None,
    dt_s: float | None = None,
    delay_pade_order: int | None = None,
    discrete: DiscreteSpec | bool | None = None,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    feedhorn_zeta: float | None = None,
) -> LoopAnalysis:
    """Analyse the unity-feedback loop of ``plant`` and ``controller``.

    Parameters
    ----------
    plant : str, PlantModel, LoopPlant or TransferFunction
        'actuator' (default), 'flexible' (feedhorn zeta 0.05 during motion, SPEC 5),
        'linearized', 'NUM/DEN' (see :func:`parse_tf`), a plant model or G(s) in BITS/bits.
    controller : str, ControllerSpec, controller object or TransferFunction
        A kind (p, lead, pi, pid, pid-lpf, pi-notch, notch: thesis gains) or a spec.
    profile : Profile, optional
        Antenna profile for the plant models and the controller period (default SF1200).
    dt_s : float, optional
        Controller period T [s] (default: the profile's, 0.01 s).
    delay_pade_order : {1, 2, 3}, optional
        Also analyse the loop with a Pade approximation of a one-period delay e^{-sT}.
    discrete : DiscreteSpec or bool, optional
        Also analyse the sampled loop (True: zoh plant, backward-Euler controller).
    settling_band, rise_limits : float, (float, float)
        Step-metric definitions (2 %, 10-90 %).
    feedhorn_zeta : float, optional
        Damping of the flexible plant's feedhorn (default 0.05).

    Returns
    -------
    LoopAnalysis

    Raises
    ------
    ConfigError
        Unknown plant/controller/method, negative gains, improper transfer functions.

    Examples
    --------
    >>> a = analyze_loop("actuator", ControllerSpec("pi", kp=5, ki=25))
    >>> a.poles.real.round(2).tolist()
    [-12.87, -3.56, -3.56]
    """
    _check_step_args(settling_band, rise_limits)
    prof, dt_s = _profile_and_period(plant, profile, dt_s)
    lp = resolve_plant(plant, prof, feedhorn_zeta=feedhorn_zeta)
    lc = resolve_controller(controller, dt_s)
    ol, cl, cancelled = build_loop(lp.tf, lc.tf)
    with _quiet():
        eigs = eigenvalues(control.poles(cl))
        zeros = tuple(_sorted_roots(control.zeros(cl)))
    stable = _stable([e.value for e in eigs], None)
    internally = stable and _stable(cancelled, None)
    step = step_characteristics(cl, settling_band=settling_band, rise_limits=rise_limits)
    bands = {"settling_band": settling_band, "rise_limits": rise_limits}
    delay = None
    if delay_pade_order is not None:
        delay = delay_effect(ol, dt_s, delay_pade_order, **bands)
    disc = None
    spec = _discrete_spec(discrete, dt_s)
    if spec is not None:
        disc = discrete_loop(lp.tf, lc.tf, spec, continuous_closed_loop=cl, **bands)
    return LoopAnalysis(
        plant=lp,
        controller=lc,
        dt_s=float(dt_s),
        open_loop=ol,
        closed_loop=cl,
        eigenvalues=eigs,
        zeros=zeros,
        cancelled_poles=tuple(cancelled),
        stable=stable,
        internally_stable=internally,
        steady_state=steady_state(ol, stable),
        step=step,
        margins=margins(ol),
        delay=delay,
        discrete=disc,
        notes=_cancellation_notes(cancelled),
    )


def _profile_and_period(plant: Any, profile: Profile | None, dt_s: float | None):
    """(the profile, T): the default profile for a plant kind, and T checked or the profile's."""
    prof = profile
    if prof is None and (isinstance(plant, str) and "/" not in plant):
        prof = load_profile()
    if dt_s is None:
        dt_s = prof.controller.period_s if prof is not None else DEFAULT_PERIOD_S
    elif not (isinstance(dt_s, int | float) and math.isfinite(dt_s) and 0 < dt_s <= 1):
        raise ConfigError(f"T must be within 0..1 s (exclusive of 0), got {dt_s!r}")
    return prof, dt_s


def _discrete_spec(discrete: DiscreteSpec | bool | None, dt_s: float) -> DiscreteSpec | None:
    """``analyze_loop``'s ``discrete=`` as a spec with its period (None: no discrete analysis)."""
    if discrete is None or discrete is False:
        return None
    spec = DiscreteSpec() if discrete is True else discrete
    if not isinstance(spec, DiscreteSpec):
        raise ConfigError(f"discrete must be a DiscreteSpec or True, got {discrete!r}")
    if spec.dt_s is None:
        spec = DiscreteSpec(dt_s, spec.plant_method, spec.controller_method, spec.delay_periods)
    return spec


def _cancellation_notes(cancelled) -> tuple[str, ...]:
    """The note on exact pole-zero cancellations in C(s) G(s), if any."""
    if not len(cancelled):
        return ()
    return (
        "exact pole-zero cancellation in C(s) G(s): "
        + ", ".join(format_complex(p) for p in cancelled if p.imag >= 0)
        + " (still an internal closed-loop mode, invisible from the reference)",
    )


def closed_loop_poles(plant: Any, controller: Any, **kw) -> np.ndarray:
    """Shortcut: the closed-loop poles of :func:`analyze_loop` (sorted)."""
    lp = resolve_plant(plant, kw.get("profile"), feedhorn_zeta=kw.get("feedhorn_zeta"))
    lc = resolve_controller(controller, kw.get("dt_s") or DEFAULT_PERIOD_S)
    _, cl, _ = build_loop(lp.tf, lc.tf)
    return _sorted_roots(control.poles(cl))
