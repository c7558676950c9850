"""The Monte-Carlo sweep's data (:mod:`.montecarlo`): the job every chunk needs (picklable:
it travels to Dask workers), a chunk's compact result, and the sweep's typed result with its
per-metric distributions and failure counts (``to_dict()`` is the CLI's JSON)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConfigError
from ...plant.disturbances import Disturbances
from ...profile import Profile, profile_from_dict
from ..run.scenario import Scenario
from .spread import SAMPLED_PARAMS, FailureSpecs

__all__ = [
    "ChunkResult",
    "FailureSummary",
    "MetricSummary",
    "MonteCarloJob",
    "MonteCarloResult",
    "job_profile",
    "quantile_summary",
]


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
    fails: np.ndarray  # (b - a) x len(specs.names)
    worst: list[dict]


_profiles: dict[str, Profile] = {}


def job_profile(job: MonteCarloJob) -> Profile:
    prof = _profiles.get(job.profile_json)
    if prof is None:
        prof = profile_from_dict(json.loads(job.profile_json))
        if len(_profiles) > 8:
            _profiles.clear()
        _profiles[job.profile_json] = prof
    return prof


# --- result ----------------------------------------------------------------------------------
class _Record:
    """A typed result that reads like the dict it serialises to (``r["p50"]``)."""

    def __getitem__(self, key: str):
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)

    def keys(self):
        return self.__dataclass_fields__.keys()

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class MetricSummary(_Record):
    """The distribution of one metric over a sweep (inf: not reached by some run)."""

    min: float | None
    p50: float | None
    p95: float | None
    max: float | None
    not_reached: int


def wilson_ci95(failures: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial rate (scipy.stats.binomtest)."""
    from scipy.stats import binomtest

    ci = binomtest(int(failures), int(n)).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


#: what the physical specs judge: the rigid elevation, or the boresight (the flexible plant)
JUDGED_AT = ("rigid elevation", "boresight")


@dataclass(frozen=True)
class FailureSummary(_Record):
    """How many runs failed the specs, in all and by spec (with ``any``: a run that breaks
    several specs counts once there; never a sum), the specs themselves, the rate's Wilson 95 %
    interval and where the physical specs were judged (:data:`JUDGED_AT`)."""

    count: int
    rate: float
    by_spec: dict[str, int]
    specs: dict
    rate_ci95: tuple[float, float] = (math.nan, math.nan)
    judged_at: str = "rigid elevation"


@dataclass(frozen=True)
class MonteCarloResult:
    """A sweep's distributions, failures and worst cases.  ``to_dict()`` is the CLI's JSON:
    ``n``, ``summary`` (per metric min, p50, p95, max; null = not reached by some run),
    ``failures``, ``worst`` (with the parameters that reproduce each case), and the sweep's
    configuration.  ``values`` holds the per-scenario values of :data:`KEPT`."""

    n: int
    seed: int
    summary: dict[str, MetricSummary]
    failures: FailureSummary
    windup: int
    worst: tuple[dict, ...]
    config: dict
    values: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    job: MonteCarloJob | None = field(default=None, repr=False, compare=False)
    elapsed_s: float = field(default=0.0, compare=False)

    def __repr__(self) -> str:
        loop = self.job.base.loop_label() if self.job is not None else ""
        f = self.failures
        parts = []
        band = f.specs.get("settling_band_deg")
        settle = f"settling (+-{band:g} deg)" if band else "settling"
        for key, text, unit, digits in (("overshoot_deg", "OS", "deg", 3),
                                        ("final_error_deg", "final error", "deg", 3),
                                        ("settling_abs_s", settle, "s", 2)):  # fmt: skip
            q = self.summary.get(key)
            if q is not None and q.p95 is not None:
                parts.append(f"{text} {q.p95:.{digits}f} {unit}")
        loop = f" {loop}" if loop else ""
        u = f.specs.get("windup_u_bits")
        windup = f"{self.windup} wind-up" + (f" (peak u > {u:g} bits)" if u else "")
        return (
            f"<MonteCarloResult {self.n} runs (seed {self.seed}){loop}: {f.count} failed "
            f"({100 * f.rate:.1f} %), {windup}; p95 {', '.join(parts)}>"
        )

    def to_dict(self) -> dict:
        return {
            "n": self.n,
            "seed": self.seed,
            "summary": {k: v.to_dict() for k, v in self.summary.items()},
            "failures": self.failures.to_dict(),
            "windup": self.windup,
            "worst": list(self.worst),
            **self.config,
        }

    def worst_scenario(self, k: int = 0) -> tuple[Scenario, Profile]:
        """The ``k``-th worst case as a scenario and profile for the reference engine:
        ``Simulator(profile).run(scenario)`` reproduces its metrics.  The sampled plant
        parameters are the scenario's ``plant_params``; the profile is the sweep's own (the
        controller's feed-forward model stays the nominal one, as in the sweep)."""
        if self.job is None:
            raise ConfigError("this result carries no job to rebuild scenarios from")
        w = self.worst[k]["params"]
        prof = job_profile(self.job)
        base = self.job.base
        sc = base.replace(
            plant_params={n: w[n] for n in SAMPLED_PARAMS},
            start_bits=w["start_bits"],
            target_bits=w["target_bits"],
            duration_s=w["duration_s"],
            disturbances=Disturbances(
                load_kg=w["load_kg"],
                load_at=w["load_at"],
                wind_m_s=w["wind_m_s"],
                gust_m_s=w["gust_m_s"],
                gust_period_s=base.disturbances.gust_period_s,
                gust_model=base.disturbances.gust_model,
                gust_seed=int(self.worst[k]["index"]),
            ),
            label=f"worst {k + 1} (#{self.worst[k]['index']})",
        )
        return sc, prof


def quantile_summary(v: np.ndarray) -> MetricSummary:
    x = np.where(np.isnan(v), np.inf, v)
    if x.size == 0:
        return MetricSummary(None, None, None, None, 0)
    with np.errstate(invalid="ignore"):  # inf (not reached) sorts last; inf - inf is nan
        q = np.nan_to_num(np.quantile(x, [0.5, 0.95], method="linear"), nan=np.inf, posinf=np.inf)
    return MetricSummary(
        min=float(np.min(x)),
        p50=float(q[0]),
        p95=float(q[1]),
        max=float(np.max(x)),
        not_reached=int(np.count_nonzero(np.isnan(v))),
    )
