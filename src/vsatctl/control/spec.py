"""What controller to build: :class:`ControllerSpec`, the kinds, their thesis gains and the
settings each uses (SPEC 6; :func:`.pid.build_controller` makes the discrete block)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

from ..errors import ConfigError, is_number

ControllerKind = Literal["p", "lead", "pi", "pid", "pi-notch", "pid-lpf", "notch"]
DiscretisationMethod = Literal["backward_euler", "forward_euler", "tustin", "zoh", "foh"]
METHODS = ("backward_euler", "forward_euler", "tustin", "zoh", "foh")

DEFAULT_GAINS = {
    # thesis: PI 2.4/5 (4.2.3), PI-notch 2.5/4 (5.1.3), PID(-LPF) 2/3/0.25 (5.2.3), lead 300/20/300
    "p": {"kp": 1.0},
    "lead": {"lead": (300.0, 20.0, 300.0)},
    "pi": {"kp": 2.4, "ki": 5.0},
    "pid": {"kp": 2.0, "ki": 3.0, "kd": 0.25},
    "pi-notch": {"kp": 2.5, "ki": 4.0, "notch": (16.0, 0.05), "notch_poles": (20.0, 20.0)},
    "pid-lpf": {"kp": 2.0, "ki": 3.0, "kd": 0.25, "lpf": (82.0, 0.7)},
    "notch": {"notch": (16.0, 0.05), "notch_poles": (20.0, 20.0)},
}
KINDS = tuple(DEFAULT_GAINS)
#: the settings each kind uses; any other one given is an error
USES = {
    "p": ("kp",),
    "lead": ("lead",),
    "pi": ("kp", "ki", "acc_limit"),
    "pid": ("kp", "ki", "kd", "acc_limit"),
    "pi-notch": ("kp", "ki", "acc_limit", "notch", "notch_poles"),
    "pid-lpf": ("kp", "ki", "kd", "acc_limit", "lpf"),
    "notch": ("notch", "notch_poles"),
}


@dataclass(frozen=True)
class ControllerSpec:
    """What controller to build (:func:`build_controller`).  Unset gains take the thesis's
    values for that kind.

    Errors are in potentiometer BITS, outputs in PWM bits (the drive saturates at +-255); the
    discrete laws run at the controller period T.

    Parameters
    ----------
    kind : {"pi", "p", "lead", "pid", "pi-notch", "pid-lpf", "notch"}, optional
        The control law (default "pi").  A notch needs "pi-notch" (or "notch"), a derivative
        low-pass "pid-lpf": a filter never selects another kind.
    kp : float, optional
        Proportional gain [bits/BITS] (0..1e6; default: the thesis's, PI 2.4, PI-notch 2.5,
        PID 2, P 1).
    ki : float, optional
        Integral gain [bits/(BITS s)] (0..1e6; default PI 5, PI-notch 4, PID 3).  Kp and Ki
        may not both be 0.
    kd : float, optional
        Derivative gain [bits s/BITS] (PID kinds; default 0.25).
    acc_limit : float, optional
        Clamp of the accumulated error, |x| <= acc_limit [BITS] (> 0; integrating kinds): the
        clamp-sum anti-windup.  Default None: unclamped.
    lead : (float, float, float), optional
        Lead compensator K (s + z)/(s + p): gain K, zero z and pole p [rad/s] (all > 0;
        default 300, 20, 300).
    notch : (float, float), optional
        Notch zeros: natural frequency wn [rad/s] (> 0) and damping zeta (0 <= zeta < 1);
        default 16 rad/s, 0.05.
    notch_poles : (float, float), optional
        The notch's real poles n1, n2 [rad/s] (> 0; default 20, 20).
    lpf : (float, float), optional
        Low-pass on the derivative of "pid-lpf": cut-off wc [rad/s] and damping zeta (both
        > 0; default 82 rad/s, 0.7).
    method : {"backward_euler", "forward_euler", "tustin", "zoh", "foh"}, optional
        Discretisation of the lead compensator (default "backward_euler", the firmware's).
    fixed_point : bool, optional
        Run the law in the firmware's integer arithmetic: coefficients quantised to 1/scale
        (0.01 at the default scale 100).  Default False: floating point.
    feedforward : float, optional
        Gain K of the trajectory feed-forward through the actuator model (0..10; 0, the
        default: off; 1: the model inverse).  Needs a trajectory.
    anti_windup : {"none", "clamp-sum", "conditional", "back-calculation"}, optional
        The integrator's anti-windup (integrating kinds).  Default None: "clamp-sum" when
        ``acc_limit`` is set, else "none".  "clamp-sum" needs ``acc_limit``; the other two do
        not take it.
    kt : float, optional
        Tracking gain of the back-calculation anti-windup [1/s] (0..1e4, exclusive of 0;
        default None: Ki / Kp).  Only with ``anti_windup="back-calculation"``.

    Raises
    ------
    ConfigError
        An unknown kind or method, a setting the kind does not use, or a value out of its
        range.
    """

    kind: str = "pi"
    kp: float | None = None
    ki: float | None = None
    kd: float | None = None
    acc_limit: float | None = None
    lead: tuple[float, float, float] | None = None  # K, z, p
    notch: tuple[float, float] | None = None  # wn [rad/s], zeta
    notch_poles: tuple[float, float] | None = None  # n1, n2 [rad/s]
    lpf: tuple[float, float] | None = None  # wc [rad/s], zeta
    method: str = "backward_euler"  # discretisation of the lead
    fixed_point: bool = False
    # issue 14: trajectory feed-forward gain (0: off) and the integrator's anti-windup
    feedforward: float = 0.0
    anti_windup: str | None = None  # None: clamp-sum with acc_limit, else none
    kt: float | None = None  # back-calculation tracking gain [1/s] (None: Ki / Kp)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"controller must be one of {', '.join(KINDS)}; got {self.kind!r}")
        self._check_beyond()
        # a filter never selects another kind silently: name the explicit one (issue 19)
        for base, names, filtered in (("pi", ("notch", "notch_poles"), "pi-notch"),
                                      ("pid", ("lpf",), "pid-lpf")):  # fmt: skip
            given = [n for n in names if getattr(self, n) is not None]
            if self.kind == base and given:
                raise ConfigError(
                    f"{given[0].replace('_', '-')} needs the {filtered} controller "
                    f"(--controller {filtered}); a {base} controller has no "
                    f"{'notch' if base == 'pi' else 'derivative low-pass'}"
                )
        for name in ("kp", "ki", "kd", "acc_limit", "lead", "notch", "notch_poles", "lpf"):
            if getattr(self, name) is not None and name not in USES[self.kind]:
                raise ConfigError(
                    f"{name.replace('_', '-')} does not apply to a {self.kind} "
                    f"controller (it uses {', '.join(USES[self.kind])})"
                )
        d = DEFAULT_GAINS[self.kind]
        for name in ("kp", "ki", "kd", "lead", "notch", "notch_poles", "lpf"):
            if getattr(self, name) is None and name in d:
                object.__setattr__(self, name, d[name])
        for name in ("kp", "ki", "kd", "acc_limit"):
            v = getattr(self, name)
            if v is not None and not (is_number(v) and v >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0, got {v!r}")
            if v is not None and v > 1e6:
                raise ConfigError(f"{name} must be within 0..1e6, got {v:g}")
            if v is not None and 0 < v < 1e-9:  # numerically zero: kt/ki etc. would overflow
                raise ConfigError(f"{name} must be 0 or within 1e-9..1e6, got {v:g}")
        if self.acc_limit is not None and self.acc_limit <= 0:
            raise ConfigError(f"acc_limit must be > 0 BITS, got {self.acc_limit:g}")
        if (
            self.kind in ("pi", "pi-notch", "pid", "pid-lpf")
            and (self.kp or 0) + (self.ki or 0) == 0
        ):
            raise ConfigError("kp and ki are both 0: the controller would never move the antenna")
        if self.kind == "p" and not self.kp:
            raise ConfigError("kp must be > 0 for a P controller")
        if self.lead is not None:
            k, z, p = self.lead
            if not all(math.isfinite(v) and v > 0 for v in (k, z, p)):
                raise ConfigError(f"lead K,Z,P must be positive numbers, got {self.lead}")
        if self.notch is not None:
            wn, zeta = self.notch
            if not (math.isfinite(wn) and wn > 0 and math.isfinite(zeta) and 0 <= zeta < 1):
                raise ConfigError(
                    f"notch WN,ZETA must have WN > 0 rad/s and ZETA in 0..1, got {self.notch}"
                )
        if self.notch_poles is not None and not all(
            math.isfinite(v) and v > 0 for v in self.notch_poles
        ):
            raise ConfigError(f"notch poles must be positive, got {self.notch_poles}")
        if self.lpf is not None:
            wc, zeta = self.lpf
            if not (math.isfinite(wc) and wc > 0 and math.isfinite(zeta) and zeta > 0):
                raise ConfigError(f"lpf WC,ZETA must be positive, got {self.lpf}")
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {', '.join(METHODS)}; got {self.method!r}")

    def _check_beyond(self) -> None:
        """Feed-forward and anti-windup (issue 14): ranges, and which kinds they apply to."""
        from .antiwindup import MODES

        ff = self.feedforward
        if not (is_number(ff) and 0 <= ff <= 10):
            raise ConfigError(f"feedforward must be within 0..10 (0 = off), got {ff!r}")
        aw = self.anti_windup
        if aw is None:  # --acc-limit alone is today's clamp-sum
            aw = "clamp-sum" if self.acc_limit is not None else "none"
            object.__setattr__(self, "anti_windup", aw)
        if aw not in MODES:
            raise ConfigError(f"anti-windup must be one of {', '.join(MODES)}; got {aw!r}")
        if aw != "none" and self.kind not in ("pi", "pid", "pi-notch", "pid-lpf"):
            raise ConfigError(
                f"anti-windup {aw} needs a controller with an integrator "
                f"(pi, pid, pi-notch, pid-lpf), not {self.kind}"
            )
        if aw == "clamp-sum" and self.acc_limit is None:
            raise ConfigError("anti-windup clamp-sum needs --acc-limit (BITS, > 0)")
        if aw in ("conditional", "back-calculation") and self.acc_limit is not None:
            raise ConfigError(f"acc-limit is the clamp-sum anti-windup; it does not go with {aw}")
        if self.kt is not None:
            if aw != "back-calculation":
                raise ConfigError(f"kt applies to anti-windup back-calculation only, not {aw}")
            if not (is_number(self.kt) and 0 < self.kt <= 1e4):
                raise ConfigError(f"kt must be within 0..1e4 1/s (exclusive of 0), got {self.kt!r}")

    def to_dict(self) -> dict:
        """JSON-ready: the set fields (the feed-forward and anti-windup only where they differ
        from their defaults).

        Returns
        -------
        dict
        """
        d = {k: v for k, v in asdict(self).items() if v is not None}
        if not self.feedforward:  # the issue-14 blocks appear only when used
            d.pop("feedforward")
        if self.anti_windup == ("clamp-sum" if self.acc_limit is not None else "none"):
            d.pop("anti_windup")
        return d

    def label(self) -> str:
        """The controller in one line, e.g. ``"PI Kp=2.4 Ki=5"`` or ``"PI Kp=16 Ki=10 conditional
        FF=1"``.

        Returns
        -------
        str
        """
        k = self.kind
        if k == "lead":
            return "lead K={:g} z={:g} p={:g}".format(*self.lead)
        if k == "notch":
            return "NOTCH wn={:g} zeta={:g} poles={:g},{:g}".format(*self.notch, *self.notch_poles)
        parts = [f"Kp={self.kp:g}"] if self.kp is not None and k != "notch" else []
        if self.ki is not None and k != "p":
            parts.append(f"Ki={self.ki:g}")
        if k in ("pid", "pid-lpf"):
            parts.append(f"Kd={self.kd:g}")
        if self.acc_limit is not None:
            parts.append(f"acc<={self.acc_limit:g}")
        if self.anti_windup not in (None, "none", "clamp-sum"):
            parts.append(self.anti_windup)
        if self.feedforward:
            parts.append(f"FF={self.feedforward:g}")
        return f"{k.upper()} " + " ".join(parts)
