"""Monte-Carlo robustness of a controller over the plant's uncertainty (issue 8).

:func:`run_montecarlo` samples ``n`` scenarios from a :class:`SpreadSpec` (by default the
thesis's inconclusive Mm, Ra and coulomb friction +/- 50 %, the dead zone +/- 30 %, a load of
0-14 kg, wind 0-15 m/s, start and target anywhere in the operating range), simulates them with
the batch simulator (full nonlinear plant, every hardware effect), and reports the
distributions of overshoot, settling time, steady-state error and peak input, the failure rate
against :class:`FailureSpecs`, and the worst cases with their parameters.

Work is done in chunks: each chunk samples its own scenarios (from the seed and the chunk's
position, so the result depends on ``seed`` and ``n`` only, not on the number of workers, the
chunk size or where a chunk ran), simulates them and returns only compact per-scenario metrics
and its own worst cases.  The chunks run on local threads or, with ``scheduler``, on a Dask
cluster (:mod:`.distributed`).  Working memory is bounded by the chunk size; what grows with
``n`` is the per-scenario metrics kept for the exact quantiles (:data:`KEPT` doubles each).
"""

from __future__ import annotations

import json
import math
import time
import tomllib
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control.pid import ControllerSpec
from ..control.trajectory import TrajectorySpec
from ..errors import ConfigError
from ..plant import PLANTS
from ..plant.disturbances import Disturbances
from ..plant.effects import HardwareEffects
from ..profile import Profile, load_profile, profile_from_dict
from . import kernel as K
from .batch import default_workers, set_metric_options, warm_up
from .scenario import Scenario
from .schema import METRIC_NAMES, NM, NSIG
from .table import PARAM_FIELDS, context_for, pack_columns, profile_with

BLOCK = 256  # sampling unit: block b draws from SeedSequence([seed, b])
DEFAULT_CHUNK = 1024  # scenarios per chunk (a multiple of BLOCK)

#: Default effects of a sweep: the SF1200 defaults with the thesis's correction gain 1.5 and
#: gravity resolved through the linkage (without it the moving mass Mm has no effect at all).
MC_EFFECTS = HardwareEffects(correction=1.5, gravity="linkage")
MC_CONTROLLER = ControllerSpec("pi", kp=2.4, ki=5.0)
MC_TRAJECTORY = TrajectorySpec(350.0, 350.0)

#: The random dimensions, in the order of the uniform draws (fixed: adding a fixed value
#: never changes the others' samples).
DIMS = (
    "start_bits",
    "target_bits",
    *PARAM_FIELDS,
    "load_kg",
    "load_at",
    "wind_m_s",
    "gust_m_s",
)
SAMPLED_PARAMS = tuple(PARAM_FIELDS)
#: per-scenario values kept for the summary (the rest is reduced inside the chunk)
KEPT = (
    "overshoot_pct",
    "settling_time_s",
    "steady_state_error_bits",
    "peak_u_bits",
    "rise_time_s",
    "saturated_s",
    "residual_oscillation_bits",
    "move_bits",
    "score",
)
SUMMARY_METRICS = KEPT[:-2]
SPEC_NAMES = ("overshoot", "settling", "steady_state_error", "peak_input")


# --- spread ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Uniform:
    """A uniform distribution between ``low`` and ``high``."""

    low: float
    high: float

    def __post_init__(self):
        lo, hi = self.low, self.high
        if not (_finite(lo) and _finite(hi) and lo <= hi):
            raise ConfigError(f"a range must be two finite numbers low <= high, got {lo}, {hi}")

    def to_dict(self) -> dict:
        return {"low": self.low, "high": self.high}


@dataclass(frozen=True)
class Relative:
    """Uniform within +/- ``pct`` % of the profile's nominal value."""

    pct: float

    def __post_init__(self):
        if not (_finite(self.pct) and 0 <= self.pct < 100):
            raise ConfigError(f"pct must be within 0..100 (exclusive), got {self.pct!r}")

    def resolve(self, nominal: float) -> Uniform:
        d = abs(nominal) * self.pct / 100.0
        return Uniform(nominal - d, nominal + d)


Param = float | Uniform | Relative


def _finite(v) -> bool:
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
        if not (_finite(self.min_move_bits) and self.min_move_bits >= 0):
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
                    from ..kinematics import ElevationLinkage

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
            "coulomb_n": (0.0, math.inf, True),
            "viscous_n_s_per_m": (0.0, math.inf, True),
            "deadzone_up_bits": (0.0, math.inf, True),
            "deadzone_down_bits": (-math.inf, 0.0, True),
            "load_kg": (0.0, 200.0, True),
            "wind_m_s": (0.0, 60.0, True),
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
        return {k: _param_json(getattr(self, k)) for k in self.__dataclass_fields__}


def _check_param(name: str, v) -> None:
    if v is None or isinstance(v, Uniform | Relative) or _finite(v):
        return
    raise ConfigError(f"{name} must be a number, a Uniform range or a Relative spread, got {v!r}")


def _parse_param(where: str, value) -> Param:
    if _finite(value):
        return float(value)
    if isinstance(value, list | tuple):
        if len(value) == 2 and all(_finite(v) for v in value):
            return Uniform(float(value[0]), float(value[1]))
        raise ConfigError(f"{where} must be [low, high] (two numbers), got {value!r}")
    if isinstance(value, dict):
        if set(value) == {"pct"} and _finite(value["pct"]):
            return Relative(float(value["pct"]))
        if set(value) == {"low", "high"} and all(_finite(v) for v in value.values()):
            return Uniform(float(value["low"]), float(value["high"]))
        raise ConfigError(f"{where} must be {{pct = P}} or {{low = L, high = H}}, got {value!r}")
    raise ConfigError(
        f"{where} must be a number, [low, high], {{pct = P}} or {{low, high}}, got {value!r}"
    )


def _param_json(v):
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
@dataclass(frozen=True)
class FailureSpecs:
    """The stated specs a run must meet (None switches a spec off).

    A run fails when its overshoot exceeds ``max_overshoot_pct`` (5 %), it does not settle
    into the band within the run (``require_settled``) or settles later than
    ``max_settling_s`` (default: no limit beyond the run, whose length is the move time plus
    the settling window), its steady-state error exceeds ``max_abs_sse_bits`` (5 BITS), or its
    peak calculated input exceeds ``max_peak_u_bits`` (255 bits: the controller asks for
    more than the hardware gives)."""

    max_overshoot_pct: float | None = 5.0
    max_settling_s: float | None = None
    require_settled: bool = True
    max_abs_sse_bits: float | None = 5.0
    max_peak_u_bits: float | None = 255.0

    def __post_init__(self):
        for name in ("max_overshoot_pct", "max_settling_s", "max_abs_sse_bits", "max_peak_u_bits"):
            v = getattr(self, name)
            if v is not None and not (_finite(v) and v > 0):
                raise ConfigError(f"{name} must be a number > 0 (or None: off), got {v!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "specs") -> FailureSpecs:
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {', '.join(sorted(unknown))}; "
                f"valid: {', '.join(cls.__dataclass_fields__)}"
            )
        return cls(**data)

    def evaluate(self, m: Mapping[str, np.ndarray], band: np.ndarray):
        """Failure flags (n x 4, in :data:`SPEC_NAMES` order) and a severity score per run:
        the largest ratio of a metric to its limit (> 1: failed)."""
        os_, st = m["overshoot_pct"], m["settling_time_s"]
        sse, pu = np.abs(m["steady_state_error_bits"]), m["peak_u_bits"]
        n = os_.size
        fails = np.zeros((n, 4), dtype=bool)
        score = np.zeros(n)
        if self.max_overshoot_pct is not None:
            r = np.nan_to_num(os_, nan=0.0) / self.max_overshoot_pct
            fails[:, 0] = r > 1
            score = np.maximum(score, r)
        unsettled = np.isnan(st)
        r_st = np.zeros(n)
        if self.max_settling_s is not None:
            r_st = np.where(unsettled, 0.0, st) / self.max_settling_s
            fails[:, 1] = r_st > 1
        if self.require_settled or self.max_settling_s is not None:
            r_st = np.where(unsettled, 1.0 + sse / band, r_st)
            fails[:, 1] |= unsettled
        score = np.maximum(score, r_st)
        if self.max_abs_sse_bits is not None:
            r = sse / self.max_abs_sse_bits
            fails[:, 2] = r > 1
            score = np.maximum(score, r)
        if self.max_peak_u_bits is not None:
            r = pu / self.max_peak_u_bits
            fails[:, 3] = r > 1
            score = np.maximum(score, r)
        return fails, score


# --- jobs and chunks -------------------------------------------------------------------------
@dataclass(frozen=True)
class MonteCarloJob:
    """Everything a chunk needs (picklable: it travels to Dask workers)."""

    n: int
    seed: int
    base: Scenario
    spread: dict  # SpreadSpec.resolve()
    specs: FailureSpecs
    profile_json: str
    duration_s: float | None
    settle_window_s: float
    band_pct: float
    n_worst: int
    chunk_size: int

    @property
    def n_chunks(self) -> int:
        return -(-self.n // self.chunk_size)

    def chunk_bounds(self, c: int) -> tuple[int, int]:
        a = c * self.chunk_size
        return a, min(a + self.chunk_size, self.n)


@dataclass
class ChunkResult:
    """Compact results of one chunk: the kept values (rows a..b) and the chunk's worst."""

    chunk: int
    start: int
    kept: np.ndarray  # (b - a) x len(KEPT)
    fails: np.ndarray  # (b - a) x 4
    worst: list[dict]


_profiles: dict[str, Profile] = {}


def _job_profile(job: MonteCarloJob) -> Profile:
    prof = _profiles.get(job.profile_json)
    if prof is None:
        prof = profile_from_dict(json.loads(job.profile_json))
        if len(_profiles) > 8:
            _profiles.clear()
        _profiles[job.profile_json] = prof
    return prof


def sample(job: MonteCarloJob, a: int, b: int) -> dict[str, np.ndarray]:
    """The sampled values of scenarios a..b-1 (``a`` a multiple of :data:`BLOCK`)."""
    if a % BLOCK:
        raise ConfigError(f"sample start {a} must be a multiple of {BLOCK}")
    blocks = []
    for blk in range(a // BLOCK, -(-b // BLOCK)):
        rng = np.random.default_rng(np.random.SeedSequence([job.seed, blk]))
        blocks.append(rng.random((BLOCK, len(DIMS))))
    u = np.concatenate(blocks)[: b - a]
    col = {name: u[:, j] for j, name in enumerate(DIMS)}
    sp = job.spread
    out: dict[str, np.ndarray] = {}

    def draw(name):
        v = sp[name]
        if isinstance(v, Uniform):
            return v.low + col[name] * (v.high - v.low)
        return np.full(b - a, float(v))

    for name in (*SAMPLED_PARAMS, "load_kg", "wind_m_s", "gust_m_s"):
        out[name] = draw(name)
    choices = np.asarray(sp["load_at"])
    out["load_at"] = choices[
        np.minimum((col["load_at"] * len(choices)).astype(int), len(choices) - 1)
    ]
    s_spec, t_spec = sp["start_bits"], sp["target_bits"]
    lo_i, hi_i = _int_range(s_spec)
    start = (
        np.clip(np.rint(draw("start_bits")), lo_i, hi_i)
        if isinstance(s_spec, Uniform)
        else draw("start_bits")
    )
    if isinstance(t_spec, Uniform):
        lo, hi = t_spec.low, t_spec.high
        m = sp["min_move_bits"]
        left = np.maximum(0.0, start - m - lo)
        right = np.maximum(0.0, hi - (start + m))
        pos = col["target_bits"] * (left + right)
        target = np.where(pos < left, lo + pos, start + m + (pos - left))
        lo_i, hi_i = _int_range(t_spec)
        target = np.clip(np.rint(target), lo_i, hi_i)
    else:
        target = draw("target_bits")
    out["start_bits"], out["target_bits"] = start, target
    return out


def _int_range(u: Uniform) -> tuple[float, float]:
    return float(math.ceil(u.low - 1e-9)), float(math.floor(u.high + 1e-9))


def move_time_s(job: MonteCarloJob, distance_bits: np.ndarray, profile: Profile) -> np.ndarray:
    """Planned duration of the moves: the trapezoid's (or, without one, the distance at the
    actuator's top speed c u_max K)."""
    d = np.abs(distance_bits)
    tr = job.base.trajectory
    if tr is None:
        top = (
            profile.actuator.model_gain_c * profile.limits.u_max_bits * job.base.effects.correction
        )
        return d / top
    v, a, dd = tr.vmax_bits_s, tr.accel_bits_s2, tr.decel
    full = v * v / (2 * a) + v * v / (2 * dd)
    v_peak = np.sqrt(2 * d * a * dd / (a + dd))
    return np.where(d >= full, d / v + v / (2 * a) + v / (2 * dd), v_peak / a + v_peak / dd)


def run_chunk(job: MonteCarloJob, c: int) -> ChunkResult:
    """Sample, simulate and reduce chunk ``c`` (runs on a local thread or a Dask worker)."""
    warm_up()
    a, b = job.chunk_bounds(c)
    prof = _job_profile(job)
    ctx = context_for(prof)
    s = sample(job, a, b)
    move = s["target_bits"] - s["start_bits"]
    if job.duration_s is not None:
        dur = np.full(b - a, float(job.duration_s))
    else:
        dur = np.round(move_time_s(job, move, prof) + job.settle_window_s, 2)
        dur = np.clip(dur, ctx.T, 3600.0)
    table = pack_columns(
        job.base,
        b - a,
        start_bits=s["start_bits"],
        target_bits=s["target_bits"],
        duration_s=dur,
        load_kg=s["load_kg"],
        load_at=s["load_at"],
        wind_m_s=s["wind_m_s"],
        gust_m_s=s["gust_m_s"],
        params={k: s[k] for k in SAMPLED_PARAMS},
        profile=prof,
        check=False,
    )
    set_metric_options(table, job.band_pct)
    out = np.full((b - a, NM), np.nan)
    n_max = int(table.n_steps.max())
    K.run_rows(table.F, table.S, table.fext, out, np.zeros((1, NSIG, 1)), n_max, False, True)
    m = {name: out[:, j] for j, name in enumerate(METRIC_NAMES)}
    band = np.maximum(job.band_pct / 100.0 * np.abs(move), 0.5)
    fails, score = job.specs.evaluate(m, band)
    kept = np.empty((b - a, len(KEPT)))
    for j, name in enumerate(KEPT):
        if name == "steady_state_error_bits":
            kept[:, j] = np.abs(m[name])
        elif name == "move_bits":
            kept[:, j] = move
        elif name == "score":
            kept[:, j] = score
        else:
            kept[:, j] = m[name]
    order = np.lexsort((np.arange(b - a), -score))[: job.n_worst]
    worst = []
    for i in order.tolist():
        params = {
            "start_bits": float(s["start_bits"][i]),
            "target_bits": float(s["target_bits"][i]),
            "duration_s": float(dur[i]),
            **{k: float(s[k][i]) for k in SAMPLED_PARAMS},
            "load_kg": float(s["load_kg"][i]),
            "load_at": str(s["load_at"][i]),
            "wind_m_s": float(s["wind_m_s"][i]),
            "gust_m_s": float(s["gust_m_s"][i]),
        }
        worst.append(
            {
                "index": a + i,
                "score": float(score[i]),
                "failed": [SPEC_NAMES[j] for j in range(4) if fails[i, j]],
                "params": params,
                "metrics": {name: float(m[name][i]) for name in METRIC_NAMES},
            }
        )
    return ChunkResult(c, a, kept, fails, worst)


# --- result ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class MonteCarloResult:
    """A sweep's distributions, failures and worst cases.  ``to_dict()`` is the CLI's JSON:
    ``n``, ``summary`` (per metric min, p50, p95, max; null = not reached by some run),
    ``failures``, ``worst`` (with the parameters that reproduce each case), and the sweep's
    configuration.  ``values`` holds the per-scenario values of :data:`KEPT`."""

    n: int
    seed: int
    summary: dict
    failures: dict
    worst: tuple[dict, ...]
    config: dict
    values: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    job: MonteCarloJob | None = field(default=None, repr=False, compare=False)
    elapsed_s: float = field(default=0.0, compare=False)

    def to_dict(self) -> dict:
        return {
            "n": self.n,
            "seed": self.seed,
            "summary": self.summary,
            "failures": self.failures,
            "worst": list(self.worst),
            **self.config,
        }

    def worst_scenario(self, k: int = 0) -> tuple[Scenario, Profile]:
        """The ``k``-th worst case as a scenario and profile for the reference engine:
        ``Simulator(profile).run(scenario)`` reproduces its metrics."""
        if self.job is None:
            raise ConfigError("this result carries no job to rebuild scenarios from")
        w = self.worst[k]["params"]
        prof = profile_with(_job_profile(self.job), {n: w[n] for n in SAMPLED_PARAMS})
        base = self.job.base
        sc = base.replace(
            start_bits=w["start_bits"],
            target_bits=w["target_bits"],
            duration_s=w["duration_s"],
            disturbances=Disturbances(
                load_kg=w["load_kg"],
                load_at=w["load_at"],
                wind_m_s=w["wind_m_s"],
                gust_m_s=w["gust_m_s"],
                gust_period_s=base.disturbances.gust_period_s,
            ),
            label=f"worst {k + 1} (#{self.worst[k]['index']})",
        )
        return sc, prof


def _quantiles(v: np.ndarray) -> dict:
    x = np.where(np.isnan(v), np.inf, v)
    if x.size == 0:
        return {"min": None, "p50": None, "p95": None, "max": None, "not_reached": 0}
    with np.errstate(invalid="ignore"):  # inf (not reached) sorts last; inf - inf is nan
        q = np.nan_to_num(np.quantile(x, [0.5, 0.95], method="linear"), nan=np.inf, posinf=np.inf)
    return {
        "min": float(np.min(x)),
        "p50": float(q[0]),
        "p95": float(q[1]),
        "max": float(np.max(x)),
        "not_reached": int(np.count_nonzero(np.isnan(v))),
    }


def run_montecarlo(
    n: int,
    *,
    controller: ControllerSpec = MC_CONTROLLER,
    trajectory: TrajectorySpec | None = MC_TRAJECTORY,
    plant: str = "nonlinear",
    effects: HardwareEffects = MC_EFFECTS,
    spread: SpreadSpec | None = None,
    specs: FailureSpecs | None = None,
    seed: int = 0,
    workers: int | None = None,
    scheduler=None,
    profile: Profile | None = None,
    duration_s: float | None = None,
    settle_window_s: float = 10.0,
    plant_dt_s: float | None = None,
    gust_period_s: float = 4.0,
    band_pct: float = 2.0,
    n_worst: int = 5,
    chunk_size: int = DEFAULT_CHUNK,
    retries: int = 2,
    progress: Callable[[int, int], None] | None = None,
) -> MonteCarloResult:
    """Simulate ``n`` sampled scenarios of one controller and summarise its robustness.

    Parameters
    ----------
    n : number of scenarios (1 .. 10 000 000).
    controller, trajectory, plant, effects : the loop under test (default: the thesis's PI
        2.4/5 with the 350/350 trapezoid on the full nonlinear plant, every SF1200 effect, the
        correction gain 1.5 and gravity through the linkage).
    spread : what varies (:class:`SpreadSpec`, default: issue 8's uncertainty).
    specs : the stated specs (:class:`FailureSpecs`).
    seed : the result depends on ``seed`` and ``n`` only (not on workers, chunks or cluster).
    workers : local threads (default: the available cores).
    scheduler : a Dask scheduler address (``"tcp://host:8786"``) or a
        ``distributed.Client``: the chunks run on that cluster (see :mod:`.distributed`).
    duration_s : fixed simulated time per run; None (default): the planned move time plus
        ``settle_window_s``.
    band_pct : settling band [% of the move].
    n_worst : how many worst cases to report.
    chunk_size : scenarios per chunk (rounded up to a multiple of 256).
    retries : Dask only: resubmissions of a chunk whose task failed (a chunk on a worker that
        was lost is rescheduled by Dask itself).
    progress : ``progress(done, n)`` as chunks complete.

    Examples
    --------
    >>> r = run_montecarlo(64, seed=1)
    >>> sorted(r.to_dict())[:4]
    ['controller', 'duration_s', 'effects', 'failures']
    """
    t0 = time.perf_counter()
    if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 10_000_000):
        raise ConfigError(f"n must be an integer within 1..10000000, got {n!r}")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")
    if plant not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {plant!r}")
    if not (_finite(settle_window_s) and 0 < settle_window_s <= 600):
        raise ConfigError(f"settle_window_s must be within 0..600 s, got {settle_window_s!r}")
    if not (_finite(band_pct) and 0 < band_pct <= 50):
        raise ConfigError(f"band_pct must be within 0..50 %, got {band_pct!r}")
    if not (isinstance(n_worst, int) and 0 <= n_worst <= 1000):
        raise ConfigError(f"n_worst must be within 0..1000, got {n_worst!r}")
    for name, value, cls in (
        ("controller", controller, ControllerSpec),
        ("effects", effects, HardwareEffects),
        ("spread", spread, SpreadSpec),
        ("specs", specs, FailureSpecs),
        ("profile", profile, Profile),
    ):
        if not (value is None and name in ("spread", "specs", "profile")) and not isinstance(
            value, cls
        ):
            raise ConfigError(f"{name} must be a {cls.__name__}, got {value!r}")
    if trajectory is not None and not isinstance(trajectory, TrajectorySpec):
        raise ConfigError(
            f"trajectory must be a TrajectorySpec or None (no trajectory), got {trajectory!r}"
        )
    if not (isinstance(chunk_size, int) and not isinstance(chunk_size, bool) and chunk_size >= 1):
        raise ConfigError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    if duration_s is not None and not (_finite(duration_s) and 0 < duration_s <= 3600):
        raise ConfigError(
            f"duration_s must be within 0..3600 s (exclusive of 0), got {duration_s!r}"
        )
    prof = profile or load_profile()
    spread = spread or SpreadSpec()
    specs = specs or FailureSpecs()
    base = Scenario(
        controller=controller,
        trajectory=trajectory,
        plant=plant,
        effects=effects,
        duration_s=duration_s or 15.0,
        plant_dt_s=plant_dt_s,
        disturbances=Disturbances(gust_period_s=gust_period_s),
    )
    chunk = max(BLOCK, -(-int(chunk_size) // BLOCK) * BLOCK)
    resolved = spread.resolve(prof)
    job = MonteCarloJob(
        n=n,
        seed=seed,
        base=base,
        spread=resolved,
        specs=specs,
        profile_json=prof.model_dump_json(),
        duration_s=duration_s,
        settle_window_s=float(settle_window_s),
        band_pct=float(band_pct),
        n_worst=n_worst,
        chunk_size=chunk,
    )
    kept = np.empty((n, len(KEPT)))
    fails = np.zeros((n, 4), dtype=bool)
    worst: list[dict] = []
    done = 0

    def collect(res: ChunkResult) -> None:
        nonlocal done, worst
        a = res.start
        kept[a : a + res.kept.shape[0]] = res.kept
        fails[a : a + res.fails.shape[0]] = res.fails
        worst = sorted(worst + res.worst, key=lambda w: (-w["score"], w["index"]))[:n_worst]
        done += res.kept.shape[0]
        if progress is not None:
            progress(done, n)

    chunks = list(range(job.n_chunks))
    if scheduler is not None:
        from .distributed import run_chunks

        run_chunks(scheduler, job, chunks, collect, retries=retries)
    else:
        warm_up()
        workers = default_workers() if workers is None else int(workers)
        if workers < 1:
            raise ConfigError(f"workers must be >= 1, got {workers}")
        if workers == 1 or len(chunks) == 1:
            for c in chunks:
                collect(run_chunk(job, c))
        else:
            with ThreadPoolExecutor(max_workers=min(workers, len(chunks))) as pool:
                futs = [pool.submit(run_chunk, job, c) for c in chunks]
                for f in as_completed(futs):
                    collect(f.result())
    values = {name: kept[:, j] for j, name in enumerate(KEPT)}
    summary = {name: _quantiles(values[name]) for name in SUMMARY_METRICS}
    failed = fails.any(axis=1)
    failures = {
        "count": int(np.count_nonzero(failed)),
        "rate": float(np.count_nonzero(failed) / n),
        "by_spec": {name: int(np.count_nonzero(fails[:, j])) for j, name in enumerate(SPEC_NAMES)},
        "specs": specs.to_dict(),
    }
    config = {
        "controller": controller.to_dict(),
        "trajectory": None if trajectory is None else trajectory.to_dict(),
        "plant": plant,
        "effects": effects.to_dict(),
        "duration_s": duration_s,
        "settle_window_s": settle_window_s,
        "band_pct": band_pct,
        "spread": {k: _param_json(v) for k, v in resolved.items()},
        "profile": prof.name,
    }
    return MonteCarloResult(
        n=n,
        seed=seed,
        summary=summary,
        failures=failures,
        worst=tuple(worst),
        config=config,
        values=values,
        job=job,
        elapsed_s=time.perf_counter() - t0,
    )


def load_spread_file(path: str | Path, linkage=None) -> dict[str, Any]:
    """Read a Monte-Carlo study file: ``[spread]`` (:meth:`SpreadSpec.from_dict`), ``[specs]``
    (:class:`FailureSpecs` fields) and ``[loop]`` (``vsatctl simulate`` option names, e.g.
    ``controller``, ``kp``, ``trajectory``, ``plant``, ``gravity``, ``correction``).  Returns
    ``{"spread": SpreadSpec, "specs": dict, "loop": dict}``."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text("utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"spread file {p}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"spread file {p}: cannot read ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"spread file {p}: invalid TOML ({err})") from None
    extra = set(data) - {"title", "spread", "specs", "loop"}
    if extra:
        raise ConfigError(
            f"spread file {p}: unknown key(s) {', '.join(sorted(extra))}; "
            "expected title, [spread], [specs], [loop]"
        )
    for key in ("spread", "specs", "loop"):
        if key in data and not isinstance(data[key], dict):
            raise ConfigError(f"spread file {p}: {key} must be a table")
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
    "MC_CONTROLLER",
    "MC_EFFECTS",
    "MC_TRAJECTORY",
    "FailureSpecs",
    "MonteCarloJob",
    "MonteCarloResult",
    "Relative",
    "SpreadSpec",
    "Uniform",
    "load_spread_file",
    "run_chunk",
    "run_montecarlo",
    "sample",
]
