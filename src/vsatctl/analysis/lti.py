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
"""

from __future__ import annotations

import math
import re
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._lazy import control
from ..control import ControllerSpec, build_controller
from ..control.pid import METHODS, Controller, discretize
from ..errors import ConfigError, is_number, one_of, require_positive
from ..plant import FlexiblePlant, PlantModel, make_plant
from ..plant.base import clean_tf
from ..plant.params import AxisParams
from ..profile import Profile, load_profile

DEFAULT_PERIOD_S = 0.01
PLANT_KINDS = ("actuator", "flexible", "linearized", "flexible-thesis")
CONTROLLER_KINDS = ("p", "lead", "pi", "pid", "pid-lpf", "pi-notch", "notch")
_MINREAL_TOL = 1e-6  # rad/s: exact pole-zero cancellations only (the lead's -20)


# --- small helpers -----------------------------------------------------------------------------
@contextmanager
def _quiet():
    """python-control/scipy warn about badly conditioned or unstable systems; the analysis
    reports those conditions itself."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def tf_coefficients(sys) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of a SISO transfer function, leading zeros trimmed, den[0] = 1."""
    num = _trim(np.atleast_1d(np.asarray(sys.num[0][0], dtype=float)))
    den = _trim(np.atleast_1d(np.asarray(sys.den[0][0], dtype=float)))
    return num / den[0], den / den[0]


def _trim(c: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(np.abs(c) > 0)
    return c[nz[0] :] if nz.size else np.zeros(1)


def _tf(num, den, dt=None):
    num, den = np.asarray(num, float), np.asarray(den, float)
    return (
        control.tf(num / den[0], den / den[0])
        if dt is None
        else control.tf(num / den[0], den / den[0], dt)
    )


def is_proper(sys) -> bool:
    num, den = tf_coefficients(sys)
    return len(num) <= len(den)


def _sorted_roots(r) -> np.ndarray:
    """Sorted roots with numerical noise removed: a repeated root, which root-finding splits
    by about eps^(1/m) (the notch's double pole at -20 comes out as -20 ± j2e-4), is replaced
    by its cluster's mean, and imaginary parts below 1e-6 of the magnitude are dropped."""
    r = np.asarray(r, dtype=complex).ravel()
    if r.size == 0:
        return r
    r = r.copy()
    done = np.zeros(r.size, dtype=bool)
    for i in range(r.size):
        if done[i]:
            continue
        near = np.flatnonzero(np.abs(r - r[i]) < 1e-4 * max(1.0, abs(r[i])))
        if near.size > 1:
            r[near] = r[near].mean()
        done[near] = True
    scale = np.maximum(1.0, np.abs(r))
    r = np.where(np.abs(r.imag) < 1e-6 * scale, r.real + 0j, r)
    return np.sort_complex(r)


def _pairs(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def tf_to_dict(sys) -> dict:
    num, den = tf_coefficients(sys)
    d: dict[str, Any] = {"num": num.tolist(), "den": den.tolist()}
    if sys.dt not in (None, 0):
        d["dt_s"] = float(sys.dt)
    return d


def format_number(x: float, digits: int = 4) -> str:
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


def format_poly(coeffs, var: str = "s", digits: int = 4) -> str:
    """'30 s^2 + 12.77 s + 7680' (coefficients high power first)."""
    c = np.asarray(coeffs, dtype=float)
    n = len(c) - 1
    terms: list[str] = []
    for i, a in enumerate(c):
        p = n - i
        if a == 0:
            continue
        mag = abs(a)
        coef = "" if (np.isclose(mag, 1.0) and p > 0) else format_number(mag, digits)
        mono = "" if p == 0 else (var if p == 1 else f"{var}^{p}")
        body = (coef + (" " if coef and mono else "") + mono) or "1"
        sign = "-" if a < 0 else "+"
        terms.append(
            f"- {body}"
            if (not terms and sign == "-")
            else (body if not terms else f"{sign} {body}")
        )
    return " ".join(terms) if terms else "0"


def format_tf(sys, digits: int = 4) -> str:
    """One line: '(30 s^2 + 12.77 s + 7680) / (s^4 + 20.43 s^3 + 265.4 s^2 + 5120 s)'."""
    num, den = tf_coefficients(sys)
    var = "s" if sys.dt in (None, 0) else "z"
    n, d = format_poly(num, var, digits), format_poly(den, var, digits)
    n = n if len(np.flatnonzero(num)) <= 1 else f"({n})"
    return f"{n} / ({d})"


def format_factored(sys, digits: int = 4) -> str:
    """Thesis style: '9000 / (s (s + 300))', complex pairs as (s^2 + 2 zeta wn s + wn^2)."""
    var = "s" if sys.dt in (None, 0) else "z"
    num, den = tf_coefficients(sys)
    k = num[0] if num.size else 0.0

    def factors(roots) -> str:
        # s^k first, then real roots, then complex pairs, each by increasing magnitude
        groups: list[tuple[int, float, str]] = []
        for r in _sorted_roots(roots):
            if r.imag < 0:
                continue
            if r.imag > 0:
                groups.append(
                    (2, abs(r), f"({format_poly([1.0, -2 * r.real, abs(r) ** 2], var, digits)})")
                )
            elif abs(r.real) < 1e-12:
                groups.append((0, 0.0, var))
            else:
                sign = "-" if r.real > 0 else "+"
                groups.append(
                    (1, abs(r.real), f"({var} {sign} {format_number(abs(r.real), digits)})")
                )
        groups.sort(key=lambda g: (g[0], g[1]))
        out: list[str] = []
        for g in groups:
            if out and out[-1][0] == g[2]:
                out[-1][1] += 1
            else:
                out.append([g[2], 1])
        return " ".join(f if n == 1 else f"{f}^{n}" for f, n in out)

    top = factors(np.roots(num)) if num.size > 1 else ""
    bottom = factors(np.roots(den)) if den.size > 1 else "1"
    top = f"{format_number(k, digits)} {top}".strip() if not np.isclose(k, 1.0) or not top else top
    if bottom == "1":
        return top
    single = bottom == var or (bottom.startswith("(") and bottom.count("(") == 1)
    return f"{top} / {bottom}" if single else f"{top} / ({bottom})"


def format_complex(z: complex, digits: int = 4) -> str:
    if abs(z.imag) == 0:
        return format_number(z.real, digits)
    return f"{format_number(z.real, digits)} ± j{format_number(abs(z.imag), digits)}"


# --- plants and controllers --------------------------------------------------------------------
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_tf(text: str, *, name: str = "--plant"):
    """Parse 'NUM/DEN' into a continuous transfer function.

    Coefficients are listed highest power first, comma- or space-separated, optionally in
    brackets: ``30/1,20,0`` and ``[30]/[1, 20, 0]`` are both 30/(s^2 + 20 s).  An improper
    transfer function (numerator of higher degree than the denominator) is rejected.
    """
    hint = "NUM/DEN with coefficients highest power first, e.g. '30/1,20,0' or '[30]/[1,20,0]'"
    if not isinstance(text, str) or text.count("/") != 1:
        raise ConfigError(f"{name} must be {hint}; got {text!r}")
    sides = []
    for part in text.split("/"):
        body = part.strip().strip("[]() ")
        tokens = [t for t in re.split(r"[,\s;]+", body) if t]
        if not tokens or not all(re.fullmatch(_NUM, t) for t in tokens):
            raise ConfigError(f"{name} must be {hint}; got {text!r}")
        vals = np.array([float(t) for t in tokens])
        if not np.all(np.isfinite(vals)):
            raise ConfigError(f"{name} coefficients must be finite; got {text!r}")
        mags = np.abs(vals[vals != 0])
        if mags.size and not (mags.max() <= 1e100 and mags.min() >= 1e-100):
            raise ConfigError(
                f"{name} coefficients must be within 1e-100..1e100 in magnitude (or 0); "
                f"got {text!r}"
            )
        sides.append(_trim(vals))
    num, den = sides
    if not np.any(num):
        raise ConfigError(f"{name}: the numerator is zero ({text!r})")
    if not np.any(den):
        raise ConfigError(f"{name}: the denominator is zero ({text!r})")
    if len(num) > len(den):
        raise ConfigError(
            f"{name}: improper transfer function (numerator degree {len(num) - 1} > denominator "
            f"degree {len(den) - 1}) in {text!r}; a physical plant is proper"
        )
    _check_tf_scale(name, num, den, text)
    return _tf(num, den)


#: Largest pole or zero magnitude and gain range of a given transfer function: the loop's
#: polynomials multiply the plant's, and beyond these they overflow double precision.
MAX_ROOT_RAD_S = 1e6
GAIN_RANGE = (1e-30, 1e30)


def _check_tf_scale(name: str, num, den, text: str) -> None:
    gain = abs(num[0] / den[0])
    if not GAIN_RANGE[0] <= gain <= GAIN_RANGE[1]:
        raise ConfigError(
            f"{name}: gain {gain:.3g} (leading numerator over leading denominator) is outside "
            f"{GAIN_RANGE[0]:g}..{GAIN_RANGE[1]:g}; got {text!r}"
        )
    for what, poly in (("zero", num), ("pole", den)):
        roots = np.roots(poly) if len(poly) > 1 else np.zeros(0)
        big = np.abs(roots) > MAX_ROOT_RAD_S
        if not np.all(np.isfinite(roots)) or np.any(big):
            bad = roots[big | ~np.isfinite(roots)][0]
            raise ConfigError(
                f"{name}: {what} at {abs(bad):.3g} rad/s is beyond {MAX_ROOT_RAD_S:g} rad/s; "
                f"got {text!r}"
            )


@dataclass(frozen=True)
class LoopPlant:
    """A plant as the analysis uses it: a label and its transfer function BITS(s)/bits(s)."""

    label: str
    tf: Any
    kind: str = "custom"  # actuator | flexible | linearized | custom
    feedhorn_zeta: float | None = None

    def to_dict(self) -> dict:
        d = {"label": self.label, "kind": self.kind, **tf_to_dict(self.tf)}
        d["poles"] = _pairs(_sorted_roots(control.poles(self.tf)))
        d["zeros"] = _pairs(_sorted_roots(control.zeros(self.tf)))
        if self.feedhorn_zeta is not None:
            d["feedhorn_zeta"] = self.feedhorn_zeta
        return d


def resolve_plant(
    plant: Any = "actuator", profile: Profile | None = None, *, feedhorn_zeta: float | None = None
) -> LoopPlant:
    """Make a :class:`LoopPlant` from a kind ('actuator', 'flexible', 'linearized'), a
    'NUM/DEN' string, a :class:`~vsatctl.plant.PlantModel` or a python-control transfer
    function.  The flexible plant uses the in-motion feedhorn damping (0.05, SPEC 5) unless
    ``feedhorn_zeta`` is given."""
    if isinstance(plant, LoopPlant):
        return plant
    if isinstance(plant, str):
        text = plant.strip()
        if "/" in text:
            _no_zeta(feedhorn_zeta, "a given transfer function")
            tf = parse_tf(text)
            return LoopPlant(f"G(s) = {format_tf(tf)}", tf)
        kind = {"linearised": "linearized"}.get(text.lower(), text.lower())
        if kind == "nonlinear":
            raise ConfigError(
                "plant 'nonlinear' has no transfer function; analyse 'linearized' (its "
                "linearisation), 'actuator' or 'flexible', or simulate it with 'vsatctl simulate'"
            )
        one_of("plant", kind, PLANT_KINDS + ("NUM/DEN",))
        if kind == "flexible-thesis":
            return thesis_flexible_plant(profile or load_profile(), feedhorn_zeta)
        model = make_plant(kind, profile or load_profile())
        return _from_model(model, feedhorn_zeta)
    if isinstance(plant, PlantModel):
        return _from_model(plant, feedhorn_zeta)
    if isinstance(plant, control.TransferFunction):
        _no_zeta(feedhorn_zeta, "a given transfer function")
        _check_siso_continuous(plant, "plant")
        if not is_proper(plant):
            raise ConfigError("plant: improper transfer function; a physical plant is proper")
        return LoopPlant(f"G(s) = {format_tf(plant)}", plant)
    raise ConfigError(
        f"plant must be one of {', '.join(PLANT_KINDS)}, 'NUM/DEN', a PlantModel or a "
        f"transfer function; got {plant!r}"
    )


def thesis_flexible_plant(profile: Profile, zeta: float | None = None) -> LoopPlant:
    """The thesis's factorised feedhorn model (eq. 5.2, used for eqs 5.7-5.8, Tables 5-1, 5-2):

    G(s) = c a (s^2 + 2 zeta_a wna s + wna^2) / (s (s + a) (s^2 + 2 zeta wna s + wna^2)),

    zeros at the at-rest damping zeta_a (0.0133), poles at the in-motion damping zeta (0.05),
    real root at -a.  Unlike the mass-spring-damper model ('flexible', SPEC 5.4) it keeps the
    zeros fixed when zeta changes, so a notch with zeta 0.05 cancels its poles exactly (the
    thesis: 'pole-zero cancellation is assumed to occur when the Notch filter is added')."""
    p = AxisParams.from_profile(profile)
    z = p.feedhorn_zeta_motion if zeta is None else zeta
    if not (isinstance(z, int | float) and math.isfinite(z) and 0 < z < 1):
        raise ConfigError(f"feedhorn_zeta must be within 0..1 (exclusive), got {z!r}")
    w, za, a = p.feedhorn_wn_rad_s, p.feedhorn_zeta, p.model_pole_a
    num = p.model_gain_ca * np.array([1.0, 2 * za * w, w * w])
    den = np.polymul(np.polymul([1.0, 0.0], [1.0, a]), [1.0, 2 * z * w, w * w])
    return LoopPlant(
        f"flexible, thesis eq. 5.2 form (zeros zeta {za:g}, poles zeta {z:g})",
        _tf(num, den),
        "flexible-thesis",
        float(z),
    )


def _no_zeta(z, what):
    if z is not None:
        raise ConfigError(f"feedhorn_zeta applies to the flexible plant only, not to {what}")


def _from_model(model: PlantModel, feedhorn_zeta: float | None) -> LoopPlant:
    if isinstance(model, FlexiblePlant):
        z = model.zeta if feedhorn_zeta is None else feedhorn_zeta
        if not (isinstance(z, int | float) and math.isfinite(z) and 0 < z < 1):
            raise ConfigError(f"feedhorn_zeta must be within 0..1 (exclusive), got {z!r}")
        with _quiet():
            tf = clean_tf(control.ss2tf(model.state_space(zeta=float(z))))
        return LoopPlant(f"flexible (feedhorn zeta {z:g})", tf, "flexible", float(z))
    if feedhorn_zeta is not None:
        _no_zeta(feedhorn_zeta, f"the {model.kind} plant")
    try:
        tf = model.transfer_function()
    except NotImplementedError:
        raise ConfigError(f"plant '{model.kind}' has no transfer function") from None
    return LoopPlant(model.kind, tf, model.kind)


def _check_siso_continuous(sys, what: str) -> None:
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ConfigError(f"{what} must be single-input single-output")
    if sys.dt not in (None, 0):
        raise ConfigError(f"{what} must be a continuous-time transfer function (dt = 0)")


@dataclass(frozen=True)
class LoopController:
    """A controller as the analysis uses it: a label, C(s) and, when known, its spec."""

    label: str
    tf: Any
    spec: ControllerSpec | None = None

    def to_dict(self) -> dict:
        d = {"label": self.label, **tf_to_dict(self.tf)}
        d["zeros"] = _pairs(_sorted_roots(control.zeros(self.tf)))
        d["poles"] = _pairs(_sorted_roots(control.poles(self.tf)))
        if self.spec is not None:
            d["spec"] = self.spec.to_dict()
        return d


def controller_label(spec: ControllerSpec) -> str:
    """ControllerSpec.label() plus the filter parameters."""
    text = spec.label().strip()
    if spec.kind in ("pi-notch", "notch") and spec.notch is not None:
        n1, n2 = spec.notch_poles
        text += f" notch wn={spec.notch[0]:g} zeta={spec.notch[1]:g} poles={n1:g},{n2:g}"
    if spec.kind == "pid-lpf" and spec.lpf is not None:
        text += f" lpf wc={spec.lpf[0]:g} zeta={spec.lpf[1]:g}"
    return text


def resolve_controller(controller: Any = "pi", dt_s: float = DEFAULT_PERIOD_S) -> LoopController:
    """Make a :class:`LoopController` from a kind, a :class:`ControllerSpec`, a controller
    object of :mod:`vsatctl.control` or a continuous transfer function C(s)."""
    if isinstance(controller, LoopController):
        return controller
    if isinstance(controller, str):
        kind = controller.strip().lower().replace("+", "-").replace("_", "-")
        one_of("controller", kind, CONTROLLER_KINDS)
        controller = ControllerSpec(kind=kind)
    if isinstance(controller, ControllerSpec):
        c = build_controller(controller, dt_s)
        return LoopController(controller_label(controller), c.continuous_tf(), controller)
    if isinstance(controller, Controller):
        return LoopController(repr(controller), controller.continuous_tf())
    if isinstance(controller, control.TransferFunction):
        _check_siso_continuous(controller, "controller")
        return LoopController(f"C(s) = {format_tf(controller)}", controller)
    raise ConfigError(
        f"controller must be one of {', '.join(CONTROLLER_KINDS)}, a ControllerSpec, a "
        f"controller object or a transfer function; got {controller!r}"
    )


# --- eigenvalues, step, margins, steady state --------------------------------------------------
@dataclass(frozen=True)
class Eigenvalue:
    """A closed-loop eigenvalue with its time constant 1/|Re|, natural frequency |lambda|,
    damping ratio zeta = cos(beta) and, for a complex pair, beta = atan(|Im| / -Re)
    (thesis Fig. 4.19)."""

    re: float
    im: float
    time_constant_s: float
    wn_rad_s: float
    zeta: float
    beta_deg: float  # NaN for a real eigenvalue

    @classmethod
    def of(cls, z: complex) -> Eigenvalue:
        z = complex(z)
        mag = abs(z)
        tau = math.inf if z.real == 0 else 1.0 / abs(z.real)
        zeta = math.nan if mag == 0 else -z.real / mag
        beta = math.degrees(math.atan2(abs(z.imag), -z.real)) if z.imag != 0 else math.nan
        return cls(z.real, z.imag, tau, mag, zeta, beta)

    @property
    def value(self) -> complex:
        return complex(self.re, self.im)

    @property
    def is_real(self) -> bool:
        return self.im == 0

    def text(self, digits: int = 4) -> str:
        return format_complex(self.value, digits)

    def to_dict(self) -> dict:
        return {
            "re": self.re,
            "im": self.im,
            "time_constant_s": self.time_constant_s,
            "wn_rad_s": self.wn_rad_s,
            "zeta": self.zeta,
            "beta_deg": self.beta_deg,
        }


def eigenvalues(poles) -> tuple[Eigenvalue, ...]:
    return tuple(Eigenvalue.of(p) for p in _sorted_roots(poles))


def conjugate_groups(eigs) -> list[Eigenvalue]:
    """One entry per real eigenvalue or complex pair (the one with Im > 0)."""
    return [e for e in eigs if e.im >= 0]


def _stable(poles, dt) -> bool:
    p = np.asarray(poles, dtype=complex)
    if p.size == 0:
        return True
    if dt in (None, 0):
        return bool(np.all(p.real < -1e-9 * np.maximum(1.0, np.abs(p))))
    return bool(np.all(np.abs(p) < 1.0 - 1e-9))


@dataclass(frozen=True)
class StepCharacteristics:
    """Unit-step characteristics of a closed loop (python-control ``step_info`` on a fine time
    grid).  A value never reached is NaN ('not reached')."""

    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    peak: float
    peak_time_s: float
    final_value: float
    undershoot_pct: float
    settling_band: float
    rise_limits: tuple[float, float]
    t_final_s: float

    def to_dict(self) -> dict:
        return {
            "overshoot_pct": self.overshoot_pct,
            "rise_time_s": self.rise_time_s,
            "settling_time_s": self.settling_time_s,
            "peak": self.peak,
            "peak_time_s": self.peak_time_s,
            "final_value": self.final_value,
            "undershoot_pct": self.undershoot_pct,
            "settling_band": self.settling_band,
            "rise_limits": list(self.rise_limits),
            "t_final_s": self.t_final_s,
        }


def _check_step_args(settling_band, rise_limits) -> tuple[float, tuple[float, float]]:
    try:
        band = float(settling_band)
        lo, hi = (float(v) for v in rise_limits)
    except (TypeError, ValueError):
        raise ConfigError(
            "settling_band must be a number and rise_limits two numbers, e.g. 0.02 and (0.1, 0.9)"
        ) from None
    if not (math.isfinite(band) and 0 < band < 1):
        raise ConfigError(f"settling_band must be within 0..1 (e.g. 0.02 for 2 %), got {band:g}")
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi <= 1):
        raise ConfigError(f"rise_limits must satisfy 0 <= low < high <= 1, got ({lo:g}, {hi:g})")
    return band, (lo, hi)


def step_time_grid(sys, t_final_s: float | None = None, n_points: int = 20_001) -> np.ndarray:
    """A time grid long enough for the slowest mode to die out (10 time constants, 1..1000 s)
    and fine enough for the rise time (n_points samples; the sampling period if discrete)."""
    dt = sys.dt if sys.dt not in (None, 0) else None
    if t_final_s is None:
        p = np.asarray(control.poles(sys), dtype=complex)
        if dt is not None:
            p = np.log(p[np.abs(p) > 0].astype(complex)) / dt
        sig = -p.real[p.real < 0]
        t_final_s = float(np.clip(10.0 / sig.min(), 1.0, 1000.0)) if sig.size else 10.0
    if dt is not None:
        n = min(int(math.ceil(t_final_s / dt)) + 1, 200_001)
        return np.arange(n) * dt
    return np.linspace(0.0, t_final_s, n_points)


def step_characteristics(
    sys,
    *,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    t_final_s: float | None = None,
    n_points: int = 4001,
) -> StepCharacteristics:
    """Percent overshoot, rise time (``rise_limits``, default 10-90 %), settling time into
    ``settling_band`` (default 2 %) of the final value, peak, for a stable closed loop
    (continuous or discrete).  An unstable loop gives NaN everywhere.

    python-control's ``step_response`` and ``step_info`` on a grid of ``n_points`` over ten
    slowest time constants; for a continuous system the rise and the last exit from the band
    are then resolved on fine local windows (the settling window restarts from the state
    reached), so the times are exact to about 1e-6 of the horizon."""
    band, limits = _check_step_args(settling_band, rise_limits)
    with _quiet():
        t = step_time_grid(sys, t_final_s, n_points)
        nan = StepCharacteristics(
            math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, band, limits,
            float(t[-1]),
        )  # fmt: skip
        if not _stable(control.poles(sys), sys.dt):
            return nan
        final = float(np.real(sys.dcgain()))
        if not math.isfinite(final) or abs(final) < 1e-12:
            return nan
        continuous = sys.dt in (None, 0)
        lti = control.ss(sys) if continuous else sys
        r = control.step_response(lti, t, return_x=True)
        y = np.squeeze(r.outputs)
        try:
            info = control.step_info(
                y, t, final_output=final, SettlingTimeThreshold=band, RiseTimeLimits=limits
            )
            rise = float(info["RiseTime"])
        except IndexError:  # the response never reaches the upper rise limit
            info = control.step_info(
                y, t, final_output=final, SettlingTimeThreshold=band, RiseTimeLimits=(0.0, 0.0)
            )
            rise = math.nan
        settle = float(info["SettlingTime"])
        if continuous:
            dt = t[1] - t[0]
            if math.isfinite(rise):
                sgn = 1.0 if final > 0 else -1.0
                t_hi = t[np.flatnonzero(sgn * (y - limits[1] * final) >= 0)[0]]
                tw = np.linspace(0.0, t_hi + 2 * dt, 4001)
                yw = np.squeeze(control.step_response(lti, tw).outputs)
                rise = float(
                    control.step_info(yw, tw, final_output=final, RiseTimeLimits=limits)["RiseTime"]
                )
            k = int(np.searchsorted(t, settle)) if math.isfinite(settle) else 0
            if 0 < k < len(t):
                # the last exit lies in (t[k-1], t[k]]: restart there from the state reached
                x0 = (
                    np.asarray(r.states)[:, 0, k - 1]
                    if np.ndim(r.states) == 3
                    else (np.asarray(r.states)[:, k - 1])
                )
                tw = np.linspace(0.0, dt, 2001)
                yw = np.squeeze(control.forced_response(lti, tw, np.ones_like(tw), X0=x0).outputs)
                out = np.flatnonzero(np.abs(yw / final - 1) >= band)
                if out.size and out[-1] + 1 < len(tw):
                    settle = float(t[k - 1] + tw[out[-1] + 1])
    return StepCharacteristics(
        overshoot_pct=float(info["Overshoot"]),
        rise_time_s=rise,
        settling_time_s=settle,
        peak=float(info["Peak"]),
        peak_time_s=float(info["PeakTime"]),
        final_value=final,
        undershoot_pct=float(info["Undershoot"]),
        settling_band=band,
        rise_limits=limits,
        t_final_s=float(t[-1]),
    )


@dataclass(frozen=True)
class Margins:
    """Gain and phase margins of the open loop (python-control ``stability_margins``).
    ``inf`` where the phase never crosses -180 deg (JSON: null)."""

    gain_margin: float
    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover_rad_s: float  # where the gain margin is read
    gain_crossover_rad_s: float  # where the phase margin is read
    stability_margin: float  # min |1 + L(jw)|
    delay_margin_s: float  # phase margin / gain crossover: the pure delay the loop tolerates

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def margins(open_loop) -> Margins:
    with _quiet():
        gm, pm, sm, wpc, wgc, _ = control.stability_margins(open_loop)
    gm, pm, sm, wpc, wgc = (float(v) for v in (gm, pm, sm, wpc, wgc))
    gm_db = 20 * math.log10(gm) if gm > 0 and math.isfinite(gm) else (math.inf if gm else math.nan)
    dm = math.nan
    if math.isfinite(pm) and math.isfinite(wgc) and wgc > 0 and pm > 0:
        dm = math.radians(pm) / wgc  # wgc is in rad/s for discrete systems too
    return Margins(gm, gm_db, pm, wpc, wgc, sm, dm)


@dataclass(frozen=True)
class SteadyState:
    """System type and final-value steady-state errors of the unity-feedback loop
    (e_ss = lim s E(s), E = R / (1 + L)); per unit step and per unit-slope ramp (BITS/s).
    Only meaningful when the closed loop is stable (``valid``)."""

    system_type: int
    position_constant: float  # Kp = lim L
    velocity_constant_per_s: float  # Kv = lim s L
    acceleration_constant_per_s2: float  # Ka = lim s^2 L
    step_error: float
    ramp_error_s: float
    valid: bool

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def steady_state(open_loop, closed_loop_stable: bool) -> SteadyState:
    """Count the open-loop integrators (poles at s = 0, or z = 1) and evaluate the error
    constants with the final-value theorem."""
    num, den = tf_coefficients(open_loop)
    dt = open_loop.dt if open_loop.dt not in (None, 0) else None
    root = 0.0 if dt is None else 1.0
    factor = np.array([1.0, -root])

    def deflate(c):
        k = 0
        c = np.array(c, float)
        while c.size > 1 and abs(np.polyval(c, root)) <= 1e-9 * np.max(np.abs(c)):
            c, _ = np.polydiv(c, factor)
            k += 1
        return c, k

    nr, kn = deflate(num)
    dr, kd = deflate(den)
    typ = kd - kn
    k = float(np.polyval(nr, root) / np.polyval(dr, root))
    t = 1.0 if dt is None else float(dt)

    def const(order: int) -> float:
        # L ~ K / s^n (or K / (z - 1)^n): lim s^m L (or lim ((z - 1)/T)^m L)
        if typ > order:
            return math.inf
        return k / t**order if typ == order else 0.0

    kp, kv, ka = const(0), const(1), const(2)
    step_e = 1.0 / (1.0 + kp) if math.isfinite(kp) else 0.0
    ramp_e = math.inf if kv == 0 else (0.0 if math.isinf(kv) else 1.0 / kv)
    if not closed_loop_stable:
        step_e = ramp_e = math.nan
    return SteadyState(int(typ), kp, kv, ka, step_e, ramp_e, bool(closed_loop_stable))


# --- the loop ----------------------------------------------------------------------------------
def _minreal(sys):
    with _quiet():
        return control.minreal(sys, tol=_MINREAL_TOL, verbose=False)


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
    prof = profile
    if prof is None and (isinstance(plant, str) and "/" not in plant):
        prof = load_profile()
    if dt_s is None:
        dt_s = prof.controller.period_s if prof is not None else DEFAULT_PERIOD_S
    elif not (isinstance(dt_s, int | float) and math.isfinite(dt_s) and 0 < dt_s <= 1):
        raise ConfigError(f"T must be within 0..1 s (exclusive of 0), got {dt_s!r}")
    lp = resolve_plant(plant, prof, feedhorn_zeta=feedhorn_zeta)
    lc = resolve_controller(controller, dt_s)
    ol, cl, cancelled = build_loop(lp.tf, lc.tf)
    with _quiet():
        eigs = eigenvalues(control.poles(cl))
        zeros = tuple(_sorted_roots(control.zeros(cl)))
    stable = _stable([e.value for e in eigs], None)
    internally = stable and _stable(cancelled, None)
    step = step_characteristics(cl, settling_band=settling_band, rise_limits=rise_limits)
    notes = []
    if len(cancelled):
        notes.append(
            "exact pole-zero cancellation in C(s) G(s): "
            + ", ".join(format_complex(p) for p in cancelled if p.imag >= 0)
            + " (still an internal closed-loop mode, invisible from the reference)"
        )
    delay = None
    if delay_pade_order is not None:
        d = pade_delay(dt_s, delay_pade_order)
        old = ol * d
        with _quiet():
            cld = control.feedback(old, 1)
            de = eigenvalues(control.poles(cld))
        dst = _stable([e.value for e in de], None)
        delay = DelayEffect(
            int(delay_pade_order),
            dt_s,
            d,
            old,
            cld,
            de,
            dst,
            step_characteristics(cld, settling_band=settling_band, rise_limits=rise_limits),
            margins(old),
        )
    disc = None
    if discrete is not None and discrete is not False:
        spec = DiscreteSpec() if discrete is True else discrete
        if not isinstance(spec, DiscreteSpec):
            raise ConfigError(f"discrete must be a DiscreteSpec or True, got {discrete!r}")
        if spec.dt_s is None:
            spec = DiscreteSpec(dt_s, spec.plant_method, spec.controller_method, spec.delay_periods)
        disc = discrete_loop(
            lp.tf,
            lc.tf,
            spec,
            continuous_closed_loop=cl,
            settling_band=settling_band,
            rise_limits=rise_limits,
        )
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
        notes=tuple(notes),
    )


def closed_loop_poles(plant: Any, controller: Any, **kw) -> np.ndarray:
    """Shortcut: the closed-loop poles of :func:`analyze_loop` (sorted)."""
    lp = resolve_plant(plant, kw.get("profile"), feedhorn_zeta=kw.get("feedhorn_zeta"))
    lc = resolve_controller(controller, kw.get("dt_s") or DEFAULT_PERIOD_S)
    _, cl, _ = build_loop(lp.tf, lc.tf)
    return _sorted_roots(control.poles(cl))
