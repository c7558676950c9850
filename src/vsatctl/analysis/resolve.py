"""The loop's plant and controller (SPEC 5, 8; thesis ch. 4, 5): a kind, a spec, a model
or a transfer function resolved into a labelled :class:`LoopPlant` G(s) and
:class:`LoopController` C(s), including the thesis's factorised feedhorn model (eq. 5.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._lazy import control
from ..control import ControllerSpec, build_controller
from ..control.pid import Controller
from ..errors import ConfigError, one_of
from ..plant import FlexiblePlant, PlantModel, make_plant
from ..plant.base import clean_tf
from ..plant.params import AxisParams
from ..profile import Profile, load_profile
from .transfer import _pairs, _quiet, _sorted_roots, _tf, format_tf, is_proper, parse_tf, tf_to_dict

DEFAULT_PERIOD_S = 0.01
PLANT_KINDS = ("actuator", "flexible", "linearized", "flexible-thesis")
CONTROLLER_KINDS = ("p", "lead", "pi", "pid", "pid-lpf", "pi-notch", "notch")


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
