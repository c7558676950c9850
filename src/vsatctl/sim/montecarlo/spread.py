"""What a Monte-Carlo sweep varies and what it requires (issue 8): :class:`SpreadSpec` (fixed
values, :class:`Uniform` ranges or :class:`Relative` +/- percentages of the profile's values),
:class:`FailureSpecs` (the stated specs) and the study file that holds both
(:func:`load_spread_file`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ConfigError
from ...fileio import read_toml_file
from ...profile import Profile
from ..kernel.table import PARAM_FIELDS, context_for

#: the plant parameters a sweep samples
SAMPLED_PARAMS = tuple(PARAM_FIELDS)


# --- spread ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Uniform:
    """A uniform distribution between ``low`` and ``high``."""

    low: float
    high: float

    def __post_init__(self):
        lo, hi = self.low, self.high
        if not (finite(lo) and finite(hi) and lo <= hi):
            raise ConfigError(f"a range must be two finite numbers low <= high, got {lo}, {hi}")

    def to_dict(self) -> dict:
        return {"low": self.low, "high": self.high}


@dataclass(frozen=True)
class Relative:
    """Uniform within +/- ``pct`` % of the profile's nominal value."""

    pct: float

    def __post_init__(self):
        if not (finite(self.pct) and 0 <= self.pct < 100):
            raise ConfigError(f"pct must be within 0..100 (exclusive), got {self.pct!r}")

    def resolve(self, nominal: float) -> Uniform:
        d = abs(nominal) * self.pct / 100.0
        return Uniform(nominal - d, nominal + d)


Param = float | Uniform | Relative


def finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class SpreadSpec:
    """What varies in a sweep.  Each parameter is a fixed number, a :class:`Uniform` range or
    a :class:`Relative` +/- percentage of the profile's value.

    Defaults (issue 8): the thesis's inconclusive Mm, Ra (the linearised-model estimates) and
    the coulomb friction +/- 50 %, the dead zone (up and down independently) +/- 30 %, a load of
    0-14 kg behind the reflector, wind 0-15 m/s, start and target uniform over the operating
    range (``None``) with moves of at least ``min_move_bits``.  The remaining plant parameters
    stay at the profile's values unless given.
    """

    moving_mass_kg: Param = Relative(50)
    antenna_radius_m: Param = Relative(50)
    coulomb_n: Param = Relative(50)
    deadzone_up_bits: Param = Relative(30)
    deadzone_down_bits: Param = Relative(30)
    viscous_n_s_per_m: Param | None = None
    antenna_mass_kg: Param | None = None
    model_gain_c: Param | None = None
    model_pole_a_per_s: Param | None = None
    effective_mass_kg: Param | None = None
    effective_damping_n_s_per_m: Param | None = None
    thrust_constant_n_per_a: Param | None = None
    noise_counts_sigma: Param | None = None
    load_kg: Param = Uniform(0.0, 14.0)
    load_at: tuple[str, ...] = ("reflector",)
    wind_m_s: Param = Uniform(0.0, 15.0)
    gust_m_s: Param = 0.0
    start_bits: Param | None = None
    target_bits: Param | None = None
    min_move_bits: float = 100.0

    def __post_init__(self):
        for name in (*SAMPLED_PARAMS, "load_kg", "wind_m_s", "gust_m_s", "start_bits"):
            _check_param(name, getattr(self, name))
        _check_param("target_bits", self.target_bits)
        la = self.load_at
        if isinstance(la, str):
            object.__setattr__(self, "load_at", (la,))
            la = (la,)
        if not la or any(v not in ("reflector", "feedhorn") for v in la):
            raise ConfigError(f"load_at must be reflector and/or feedhorn, got {la!r}")
        if not (finite(self.min_move_bits) and self.min_move_bits >= 0):
            raise ConfigError(f"min_move_bits must be >= 0, got {self.min_move_bits!r}")

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], *, linkage=None, where: str = "spread"
    ) -> SpreadSpec:
        """From a TOML/JSON table: a number (fixed), ``[low, high]`` (uniform), ``{pct = P}``
        (+/- P % of the profile's value) or ``{low = .., high = ..}``; ``load_at`` a string or a
        list of them; ``start_deg``/``target_deg`` (through the inverse kinematics) instead of
        ``start_bits``/``target_bits``."""
        valid = {f for f in cls.__dataclass_fields__} | {"start_deg", "target_deg"}
        unknown = set(data) - valid
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {', '.join(sorted(unknown))}; "
                f"valid: {', '.join(sorted(valid))}"
            )
        kw: dict[str, Any] = {}
        for key, value in data.items():
            if key == "load_at":
                kw[key] = (value,) if isinstance(value, str) else tuple(value)
            elif key == "min_move_bits":
                kw[key] = value
            elif key in ("start_deg", "target_deg"):
                name = key.replace("_deg", "_bits")
                if name in data:
                    raise ConfigError(f"{where}: give {key} or {name}, not both")
                if linkage is None:
                    from ...kinematics import ElevationLinkage

                    linkage = ElevationLinkage()
                p = _parse_param(f"{where}.{key}", value)
                if isinstance(p, Relative):
                    raise ConfigError(f"{where}.{key}: pct is not allowed for positions")
                try:
                    if isinstance(p, Uniform):
                        lo, hi = (float(linkage.bits_from_elevation(v)) for v in (p.low, p.high))
                        kw[name] = Uniform(lo, hi)
                    else:
                        kw[name] = float(linkage.bits_from_elevation(p))
                except ValueError as err:
                    raise ConfigError(f"{where}.{key}: {err}") from None
            else:
                kw[key] = _parse_param(f"{where}.{key}", value)
        try:
            return cls(**kw)
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None

    def resolve(self, profile: Profile) -> dict[str, Any]:
        """Concrete values: every parameter a float or a :class:`Uniform` (positions within
        the operating range)."""
        ctx = context_for(profile)
        lo, hi = ctx.bits_range
        out: dict[str, Any] = {}
        for name in SAMPLED_PARAMS:
            v = getattr(self, name)
            nominal = ctx.nominal[name]
            if v is None:
                v = nominal
            elif isinstance(v, Relative):
                v = v.resolve(nominal)
            out[name] = v
        for name in ("load_kg", "wind_m_s", "gust_m_s"):
            out[name] = getattr(self, name)
        # the profile's own constraints (checked here, with the name, not deep in a chunk)
        limits = {
            "moving_mass_kg": (0.0, math.inf, False),
            "antenna_radius_m": (0.0, math.inf, False),
            "antenna_mass_kg": (0.0, math.inf, False),
            "model_gain_c": (0.0, math.inf, False),
            "model_pole_a_per_s": (0.0, math.inf, False),
            "effective_mass_kg": (0.0, math.inf, False),
            "effective_damping_n_s_per_m": (0.0, math.inf, False),
            "thrust_constant_n_per_a": (0.0, math.inf, False),
            "noise_counts_sigma": (0.0, 100.0, True),
            "coulomb_n": (0.0, math.inf, True),
            "viscous_n_s_per_m": (0.0, math.inf, True),
            "deadzone_up_bits": (0.0, math.inf, True),
            "deadzone_down_bits": (-math.inf, 0.0, True),
            "load_kg": (0.0, 200.0, True),
            "wind_m_s": (-60.0, 60.0, True),
            "gust_m_s": (0.0, 60.0, True),
        }
        for name, (low, high, closed) in limits.items():
            v = out[name]
            vals = (v.low, v.high) if isinstance(v, Uniform) else (v,)
            ok = all((low <= x <= high) if closed else (low < x <= high) for x in vals)
            if not ok:
                rng = f"{low:g}..{high:g}" if closed else f"> {low:g}"
                raise ConfigError(f"spread {name} must stay within {rng}, got {_param_text(v)}")
        out["load_at"] = self.load_at
        for name in ("start_bits", "target_bits"):
            v = getattr(self, name)
            v = Uniform(lo, hi) if v is None else v
            vals = (v.low, v.high) if isinstance(v, Uniform) else (v,)
            if any(not (lo - 1e-9 <= x <= hi + 1e-9) for x in vals):
                raise ConfigError(
                    f"spread {name} must stay within {lo:.1f}..{hi:.1f} BITS (operating range "
                    f"of profile {profile.name}), got {_param_text(v)}"
                )
            out[name] = v
        out["min_move_bits"] = float(self.min_move_bits)
        t = out["target_bits"]
        if isinstance(t, Uniform) and (t.high - t.low) < 2 * self.min_move_bits + 1:
            raise ConfigError(
                f"spread target_bits range {_param_text(t)} is too narrow for "
                f"min_move_bits {self.min_move_bits:g}"
            )
        return out

    def to_dict(self) -> dict:
        return {k: param_json(getattr(self, k)) for k in self.__dataclass_fields__}


def _check_param(name: str, v) -> None:
    if v is None or isinstance(v, Uniform | Relative) or finite(v):
        return
    raise ConfigError(f"{name} must be a number, a Uniform range or a Relative spread, got {v!r}")


def _parse_param(where: str, value) -> Param:
    if finite(value):
        return float(value)
    if isinstance(value, list | tuple):
        if len(value) == 2 and all(finite(v) for v in value):
            return Uniform(float(value[0]), float(value[1]))
        raise ConfigError(f"{where} must be [low, high] (two numbers), got {value!r}")
    if isinstance(value, dict):
        if set(value) == {"pct"} and finite(value["pct"]):
            return Relative(float(value["pct"]))
        if set(value) == {"low", "high"} and all(finite(v) for v in value.values()):
            return Uniform(float(value["low"]), float(value["high"]))
        raise ConfigError(f"{where} must be {{pct = P}} or {{low = L, high = H}}, got {value!r}")
    raise ConfigError(
        f"{where} must be a number, [low, high], {{pct = P}} or {{low, high}}, got {value!r}"
    )


def param_json(v):
    if isinstance(v, Uniform):
        return v.to_dict()
    if isinstance(v, Relative):
        return {"pct": v.pct}
    if isinstance(v, dict) and set(v) == {"low", "high"}:
        return v
    if isinstance(v, dict) and set(v) == {"pct"}:
        return v
    if isinstance(v, tuple):
        return list(v)
    return v


def _param_text(v) -> str:
    if isinstance(v, Uniform):
        return f"{v.low:g}..{v.high:g}"
    return f"{v:g}"


# --- specs -----------------------------------------------------------------------------------
#: the physical specs always judged (issue 15), in the order of the failure columns
PHYSICAL_SPECS = ("final_error_deg", "overshoot_deg", "settling_deg")
#: the percent/BITS specs, judged only when their limit is given (field of each)
OPTIONAL_SPECS = {
    "overshoot_pct": "max_overshoot_pct",
    "settling_pct": "require_settled",
    "steady_state_error_bits": "max_abs_sse_bits",
    "peak_u_bits": "max_peak_u_bits",
}
#: the metrics the physical specs judge: the rigid elevation's, or the boresight's (rigid +
#: feedhorn, on the flexible plant)
RIGID_KEYS = {"final": "final_error_deg", "overshoot": "overshoot_deg",
              "settling": "settling_abs_s"}  # fmt: skip
BORESIGHT_KEYS = {"final": "boresight_final_error_deg", "overshoot": "boresight_overshoot_deg",
                  "settling": "boresight_settling_s"}  # fmt: skip
#: the physical limits a profile's ``[specs]`` supplies when they are not given
_FROM_PROFILE = ("final_error_max_deg", "overshoot_max_deg", "settling_band_deg", "windup_u_bits")


@dataclass(frozen=True)
class FailureSpecs:
    """The stated specs a run must meet (issue 15: in degrees of pointing error).

    Always judged, with limits from the profile's ``[specs]`` unless given here:
    ``final_error_deg`` (|final pointing error| > ``final_error_max_deg``, 0.1 deg),
    ``overshoot_deg`` (overshoot beyond the target > ``overshoot_max_deg``, 0.2 deg) and
    ``settling_deg`` (not settled to +/- ``settling_band_deg``, 0.05 deg, within the run, or
    later than ``max_settling_s`` when that is given).  A peak calculated input above
    ``windup_u_bits`` (255) is counted as windup, never a failure.

    The percent/BITS specs of issue 8 join only when given: ``overshoot_pct``
    (``max_overshoot_pct``), ``settling_pct`` (``require_settled``: not in the percent band at
    the end of the run), ``steady_state_error_bits`` (``max_abs_sse_bits``) and
    ``peak_u_bits`` (``max_peak_u_bits``)."""

    final_error_max_deg: float | None = None
    overshoot_max_deg: float | None = None
    settling_band_deg: float | None = None
    windup_u_bits: float | None = None
    max_settling_s: float | None = None
    max_overshoot_pct: float | None = None
    require_settled: bool = False
    max_abs_sse_bits: float | None = None
    max_peak_u_bits: float | None = None

    def __post_init__(self):
        for name in (*_FROM_PROFILE, "max_overshoot_pct", "max_settling_s", "max_abs_sse_bits",
                     "max_peak_u_bits"):  # fmt: skip
            v = getattr(self, name)
            if v is not None and not (finite(v) and v > 0):
                raise ConfigError(f"{name} must be a number > 0 (or None: off), got {v!r}")
        if not isinstance(self.require_settled, bool):
            raise ConfigError(
                f"require_settled must be true or false, got {self.require_settled!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)

    def resolve(self, profile: Profile) -> FailureSpecs:
        """These specs with the physical limits not given taken from ``profile.specs``."""
        s = profile.specs
        return replace(
            self,
            **{n: float(getattr(s, n)) for n in _FROM_PROFILE if getattr(self, n) is None},
        )

    @property
    def names(self) -> tuple[str, ...]:
        """The specs judged, in the order of the failure columns."""
        opt = tuple(k for k, f in OPTIONAL_SPECS.items() if getattr(self, f) not in (None, False))
        return PHYSICAL_SPECS + opt

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "specs") -> FailureSpecs:
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {', '.join(sorted(unknown))}; "
                f"valid: {', '.join(cls.__dataclass_fields__)}"
            )
        return cls(**data)

    def evaluate(self, m: Mapping[str, np.ndarray], band: np.ndarray, *, boresight=False):
        """Failure flags (n x len(:attr:`names`), in that order) and a severity score per run:
        the largest ratio of a metric to its limit (> 1: failed).  ``m`` holds the kernel's
        step metrics (the settling ones into +/- ``settling_band_deg``), ``band`` the percent
        band in BITS.  ``boresight`` (the flexible plant): the physical specs judge where the
        beam points (the boresight's final error, overshoot and settling), not the rigid
        elevation.  Call on resolved specs (:meth:`resolve`)."""
        if any(getattr(self, n) is None for n in _FROM_PROFILE):
            raise ConfigError("FailureSpecs.evaluate needs resolved specs (call resolve(profile))")
        names = self.names
        n = m["overshoot_deg"].size
        fails = np.zeros((n, len(names)), dtype=bool)
        score = np.zeros(n)

        def judge(name, ratio, failed=None):
            nonlocal score
            j = names.index(name)
            fails[:, j] = ratio > 1 if failed is None else failed
            score = np.maximum(score, ratio)

        key = BORESIGHT_KEYS if boresight else RIGID_KEYS
        fe = np.abs(m[key["final"]])
        judge("final_error_deg", fe / self.final_error_max_deg)
        # a move of zero length has no overshoot (NaN): nothing to judge
        over = np.nan_to_num(m[key["overshoot"]], nan=0.0)
        judge("overshoot_deg", over / self.overshoot_max_deg)
        st = m[key["settling"]]
        unsettled = np.isnan(st)
        r_st = np.zeros(n)
        if self.max_settling_s is not None:
            r_st = np.where(unsettled, 0.0, st) / self.max_settling_s
        # not settled: at least 1, and worse the farther from the band it ended
        r_st = np.where(unsettled, 1.0 + fe / self.settling_band_deg, r_st)
        judge("settling_deg", r_st, unsettled | (r_st > 1))
        sse = np.abs(m["steady_state_error_bits"])
        if self.max_overshoot_pct is not None:
            judge(
                "overshoot_pct", np.nan_to_num(m["overshoot_pct"], nan=0.0) / self.max_overshoot_pct
            )
        if self.require_settled:
            out = np.isnan(m["settling_time_s"])
            fin = np.abs(m["final_error_bits"])
            judge("settling_pct", np.where(out, 1.0 + fin / band, 0.0), out)
        if self.max_abs_sse_bits is not None:
            judge("steady_state_error_bits", np.nan_to_num(sse, nan=0.0) / self.max_abs_sse_bits)
        if self.max_peak_u_bits is not None:
            judge("peak_u_bits", m["peak_u_bits"] / self.max_peak_u_bits)
        return fails, score

    def windup(self, m: Mapping[str, np.ndarray]) -> np.ndarray:
        """Runs whose peak calculated input exceeds ``windup_u_bits`` (reported, not failed)."""
        return m["peak_u_bits"] > self.windup_u_bits


def load_spread_file(path: str | Path, linkage=None) -> dict[str, Any]:
    """Read a Monte-Carlo study file: ``[spread]`` (:meth:`SpreadSpec.from_dict`), ``[specs]``
    (:class:`FailureSpecs` fields) and ``[loop]`` (``vsatctl simulate`` option names, e.g.
    ``controller``, ``kp``, ``trajectory``, ``plant``, ``gravity``, ``correction``).  Returns
    ``{"spread": SpreadSpec, "specs": dict, "loop": dict}``."""
    p = Path(path)
    data = read_toml_file(p, "spread file", "title, [spread], [specs], [loop]")
    spread = SpreadSpec.from_dict(data.get("spread", {}), linkage=linkage, where=f"{p} [spread]")
    specs = data.get("specs", {})
    FailureSpecs.from_dict(specs, where=f"{p} [specs]")
    return {
        "title": data.get("title", ""),
        "spread": spread,
        "specs": specs,
        "loop": data.get("loop", {}),
    }


__all__ = [
    "FailureSpecs",
    "Param",
    "Relative",
    "SpreadSpec",
    "Uniform",
    "finite",
    "load_spread_file",
    "param_json",
]
