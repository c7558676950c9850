"""The controller period T in the loop (SPEC 8; thesis eq. 4.4, Table 4-3): a pure delay of one
period by its Pade approximation (:class:`DelayEffect`), and the sampled loop -- plant and
controller each discretised by its own method, the closed-loop poles in the z-plane and the
unit-circle verdict (:class:`DiscreteLoop`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._lazy import control
from ..control.pid import METHODS, discretize
from ..errors import ConfigError, is_number, one_of, require_positive
from .characteristics import (
    Eigenvalue,
    Margins,
    SteadyState,
    StepCharacteristics,
    _stable,
    eigenvalues,
    margins,
    steady_state,
    step_characteristics,
)
from .resolve import DEFAULT_PERIOD_S
from .transfer import (
    _minreal,
    _pairs,
    _quiet,
    _sorted_roots,
    _tf,
    _trim,
    is_proper,
    tf_coefficients,
    tf_to_dict,
)


@dataclass(frozen=True)
class DelayEffect:
    """The loop with a Pade approximation of a pure delay of one controller period."""

    pade_order: int
    delay_s: float
    delay_tf: Any
    open_loop: Any
    closed_loop: Any
    eigenvalues: tuple[Eigenvalue, ...]
    stable: bool
    step: StepCharacteristics
    margins: Margins

    @property
    def poles(self) -> np.ndarray:
        return np.array([e.value for e in self.eigenvalues])

    def to_dict(self) -> dict:
        return {
            "pade_order": self.pade_order,
            "delay_s": self.delay_s,
            "pade": tf_to_dict(self.delay_tf),
            "poles": _pairs(self.poles),
            "eigenvalues": [e.to_dict() for e in self.eigenvalues],
            "stable": self.stable,
            "step": self.step.to_dict(),
            "margins": self.margins.to_dict(),
        }


def pade_delay(delay_s: float, order: int):
    """e^{-sT} by python-control's Pade approximation; order 2 is the thesis's eq. 4.4
    (1 - Ts/2 + T^2 s^2/12)/(1 + Ts/2 + T^2 s^2/12)."""
    if not isinstance(order, int | np.integer) or isinstance(order, bool) or not 1 <= order <= 3:
        raise ConfigError(f"Pade order must be 1, 2 or 3, got {order!r}")
    delay_s = require_positive("delay", delay_s, unit="s")
    num, den = control.pade(delay_s, int(order))
    return _tf(num, den)


def delay_effect(
    open_loop,
    dt_s: float,
    pade_order: int,
    *,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> DelayEffect:
    """The loop ``open_loop`` with a Pade approximation (``pade_order``) of a one-period delay
    ``dt_s`` in it: closed loop, eigenvalues, BIBO verdict, step and margins."""
    d = pade_delay(dt_s, pade_order)
    old = open_loop * d
    with _quiet():
        cld = control.feedback(old, 1)
        de = eigenvalues(control.poles(cld))
    dst = _stable([e.value for e in de], None)
    return DelayEffect(
        int(pade_order),
        dt_s,
        d,
        old,
        cld,
        de,
        dst,
        step_characteristics(cld, settling_band=settling_band, rise_limits=rise_limits),
        margins(old),
    )


@dataclass(frozen=True)
class DiscreteSpec:
    """How to discretise the loop for :func:`analyze_loop` (``discrete=``).

    Parameters
    ----------
    dt_s : float, optional
        Sampling period T [s] (1e-5..1).  Default None: the controller period of the analysis
        (the profile's, 0.01 s).
    plant_method : {"zoh", "foh", "tustin", "backward_euler", "forward_euler"}, optional
        Discretisation of the plant (default "zoh").
    controller_method : {"backward_euler", "forward_euler", "tustin", "zoh", "foh"}, optional
        Discretisation of the controller (default "backward_euler", the firmware's).
    delay_periods : int, optional
        A pure delay of whole periods z^-d in the loop (computation delay; 0..10, default 0).

    Raises
    ------
    ConfigError
        An unknown method or a value out of its range.
    """

    dt_s: float | None = None  # None: the profile's controller period
    plant_method: str = "zoh"
    controller_method: str = "backward_euler"
    delay_periods: int = 0

    def __post_init__(self):
        one_of("plant_method", self.plant_method, METHODS)
        one_of("controller_method", self.controller_method, METHODS)
        if self.dt_s is not None and not (is_number(self.dt_s) and 1e-5 <= self.dt_s <= 1):
            raise ConfigError(f"T must be within 1e-05..1 s, got {self.dt_s!r}")
        dp = self.delay_periods
        if not isinstance(dp, int) or isinstance(dp, bool) or not 0 <= dp <= 10:
            raise ConfigError(f"delay_periods must be an integer 0..10, got {self.delay_periods!r}")

    def to_dict(self) -> dict:
        """JSON-ready: the fields.

        Returns
        -------
        dict
        """
        return dict(self.__dict__)


def discretize_tf(sys, dt_s: float, method: str):
    """Discretise a continuous transfer function with ``method``.

    Proper systems go to :func:`vsatctl.control.pid.discretize` (python-control's
    ``sample_system``).  An improper one (an unfiltered PID, whose differentiator has no
    state-space form) is mapped by the substitution itself -- backward Euler
    s = (z - 1)/(T z) as the firmware, forward Euler s = (z - 1)/T, or Tustin
    s = 2 (z - 1)/(T (z + 1)) --; zoh and foh need a proper system."""
    one_of("method", method, METHODS)
    if is_proper(sys):
        with _quiet():
            return discretize(sys, dt_s, method)
    if method in ("zoh", "foh"):
        raise ConfigError(
            f"an improper controller (PID without filter) has no {method} equivalent; use "
            "backward_euler (the firmware's), tustin, or pid-lpf"
        )
    alpha = {"backward_euler": 1.0, "forward_euler": 0.0, "tustin": 0.5}[method]
    num, den = tf_coefficients(sys)
    n = max(len(num), len(den)) - 1
    zm1 = np.array([1.0, -1.0])  # z - 1
    hold = np.array([alpha * dt_s, (1.0 - alpha) * dt_s])  # T (alpha z + 1 - alpha)
    if alpha == 0.0:
        hold = np.array([dt_s])

    def sub(c):
        c = np.concatenate([np.zeros(n + 1 - len(c)), c])  # pad to degree n
        out = np.zeros(1)
        for i, a in enumerate(c):
            k = n - i  # power of s
            term = np.array([a])
            for _ in range(k):
                term = np.polymul(term, zm1)
            for _ in range(n - k):
                term = np.polymul(term, hold)
            out = np.polyadd(out, term)
        return _trim(out)

    nz, dz = sub(num), sub(den)
    if len(nz) > len(dz):
        raise ConfigError(
            f"{method} makes this improper controller non-causal; use backward_euler or tustin"
        )
    return _tf(nz, dz, dt_s)


def discrete_closed_loop(
    plant_tf,
    controller_tf,
    dt_s: float,
    plant_method: str = "zoh",
    controller_method: str = "backward_euler",
    delay_periods: int = 0,
):
    """(G(z), C(z), L(z) = C(z) G(z) z^-d, closed loop L/(1 + L)) with the plant and the
    controller each discretised by its own method."""
    gz = discretize_tf(plant_tf, dt_s, plant_method)
    cz = discretize_tf(controller_tf, dt_s, controller_method)
    lz = cz * gz
    if delay_periods:
        lz = lz * _tf([1.0], [1.0] + [0.0] * delay_periods, dt_s)
    lz = _minreal(lz)
    with _quiet():
        clz = control.feedback(lz, 1)
    return gz, cz, lz, clz


@dataclass(frozen=True)
class DiscreteLoop:
    """The sampled loop: plant and controller each discretised, the closed-loop poles in the
    z-plane and the unit-circle verdict.  ``sampled_poles`` are the continuous closed-loop poles
    mapped by z = e^{sT} (the closed loop sampled as a whole with zoh, for comparison)."""

    spec: DiscreteSpec
    dt_s: float
    plant_tf: Any
    controller_tf: Any
    open_loop: Any
    closed_loop: Any
    poles: tuple[complex, ...]
    stable: bool
    sampled_poles: tuple[complex, ...]
    steady_state: SteadyState
    step: StepCharacteristics

    @property
    def magnitudes(self) -> np.ndarray:
        return np.abs(np.asarray(self.poles, dtype=complex))

    def to_dict(self) -> dict:
        return {
            **self.spec.to_dict(),
            "dt_s": self.dt_s,
            "plant": tf_to_dict(self.plant_tf),
            "controller": tf_to_dict(self.controller_tf),
            "open_loop": tf_to_dict(self.open_loop),
            "closed_loop": tf_to_dict(self.closed_loop),
            "poles": _pairs(self.poles),
            "pole_magnitudes": self.magnitudes.tolist(),
            "stable": self.stable,
            "sampled_poles": _pairs(self.sampled_poles),
            "steady_state": self.steady_state.to_dict(),
            "step": self.step.to_dict(),
        }


def discrete_loop(
    plant_tf,
    controller_tf,
    spec: DiscreteSpec,
    *,
    continuous_closed_loop=None,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> DiscreteLoop:
    """Discretise plant and controller separately, close the loop in z, verdict |z| < 1."""
    dt = spec.dt_s if spec.dt_s is not None else DEFAULT_PERIOD_S
    gz, cz, lz, clz = discrete_closed_loop(
        plant_tf, controller_tf, dt, spec.plant_method, spec.controller_method, spec.delay_periods
    )
    with _quiet():
        poles = _sorted_roots(control.poles(clz))
        sampled = ()
        if continuous_closed_loop is not None:
            sampled = tuple(
                _sorted_roots(control.poles(control.sample_system(continuous_closed_loop, dt)))
            )
    stable = _stable(poles, dt)
    return DiscreteLoop(
        spec=spec,
        dt_s=dt,
        plant_tf=gz,
        controller_tf=cz,
        open_loop=lz,
        closed_loop=clz,
        poles=tuple(poles),
        stable=stable,
        sampled_poles=sampled,
        steady_state=steady_state(lz, stable),
        step=step_characteristics(clz, settling_band=settling_band, rise_limits=rise_limits),
    )
