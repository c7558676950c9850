"""Judge several loops on the same plants and the same Monte-Carlo samples against the
physical specs, and say which pass (the report's verdict, issue 15 item 3).

Every candidate runs on every plant of ``plants`` with the same seed, so each sees the same
antennas, loads, winds and moves (common random numbers): two candidates differ by their
loops, not by their luck.  A candidate **passes** when its Monte-Carlo failure rate ("any
spec": a run that breaks two specs counts once) is at most ``max_failure_rate`` on *every*
plant; the recommended loop is the passing candidate with the shortest mean time to transmit
over the representative moves (its worst plant), and there is none when nothing passes.

Today's plants are separate models: "nonlinear" (the rigid antenna through the exact linkage,
gravity resolved through it) and "flexible" (the actuator and the antenna coupled by the
feedhorn spring).  Each candidate is judged on both; when a plant with both (linkage and
feedhorn mode) lands, :data:`VERDICT_PLANTS` becomes that one plant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError, is_number
from ..loop import ResolvedLoop
from ..plant import PLANTS
from ..profile import Profile, load_profile
from ..sim.montecarlo.checks import check_sample_size
from ..sim.montecarlo.sweep import BLOCK, SpreadSpec, sample
from .evaluate import (
    Judge,
    MovesOutcome,
    SampleOutcome,
    _job,
    judging_setup,
    wilson_ci95,
)
from .parallel import chunk_mapper
from .specs import PhysicalSpecs

#: The plants every candidate is judged on.  The one hook for a combined plant (linkage and
#: feedhorn mode in one model): when it is in :data:`vsatctl.plant.PLANTS`, set this to
#: ``("combined",)`` (or its name) and the verdict judges on it alone.
VERDICT_PLANTS: tuple[str, ...] = ("nonlinear", "flexible")

#: what each plant is, in words (for the page)
PLANT_WORDS = {
    "nonlinear": "rigid antenna through the exact linkage (gravity through the linkage)",
    "flexible": "two-mass feedhorn mode (actuator and antenna coupled by the feedhorn spring)",
    "linearized": "linearised linkage",
    "actuator": "actuator only",
}


@dataclass(frozen=True)
class Candidate:
    """A loop under comparison (its ``plant`` is replaced by each plant judged)."""

    label: str
    loop: ResolvedLoop
    note: str = ""


@dataclass(frozen=True)
class Judgement:
    """One candidate on one plant: the Monte-Carlo sample and the representative moves."""

    plant: str
    sample: SampleOutcome
    moves: MovesOutcome

    @property
    def rate(self) -> float:
        return self.sample.rate

    @property
    def ci95(self) -> tuple[float, float]:
        return wilson_ci95(self.sample.count, self.sample.n)

    def quantile(self, metric: str, q: str = "p95"):
        """A quantile of the sample's summary (None: decided by a run that never reached it)."""
        return self.sample.summary()[metric][q]

    def to_dict(self) -> dict:
        return {
            "plant": self.plant,
            "failure_rate": self.rate,
            "failure_rate_ci95": list(self.ci95),
            "by_spec": self.sample.by_spec(),
            "windup": int(np.count_nonzero(self.sample.windup)),
            "summary": self.sample.summary(),
            "objective_s": self.moves.objective_s,
            "moves": self.moves.to_dict()["moves"],
        }


@dataclass(frozen=True)
class CandidateVerdict:
    candidate: Candidate
    on: dict[str, Judgement]  # plant -> judgement, in the order of the plants

    @property
    def label(self) -> str:
        return self.candidate.label

    def passes(self, limit: float) -> bool:
        return all(j.rate <= limit for j in self.on.values())

    @property
    def worst_rate(self) -> float:
        return max(j.rate for j in self.on.values())

    @property
    def objective_s(self) -> float:
        """Mean time to transmit over the representative moves, on its slowest plant."""
        return max(j.moves.objective_s for j in self.on.values())

    def failing_plants(self, limit: float) -> list[str]:
        return [p for p, j in self.on.items() if j.rate > limit]


@dataclass(frozen=True)
class Comparison:
    verdicts: tuple[CandidateVerdict, ...]
    plants: tuple[str, ...]
    n: int
    seed: int
    max_failure_rate: float
    specs: PhysicalSpecs

    def __getitem__(self, label: str) -> CandidateVerdict:
        for v in self.verdicts:
            if v.label == label:
                return v
        raise KeyError(label)

    def passing(self) -> list[str]:
        return [v.label for v in self.verdicts if v.passes(self.max_failure_rate)]

    def failing(self) -> list[str]:
        return [v.label for v in self.verdicts if not v.passes(self.max_failure_rate)]

    @property
    def recommended(self) -> str | None:
        """The passing candidate with the shortest mean time to transmit (then the lowest
        worst failure rate); None when no candidate passes."""
        ok = [v for v in self.verdicts if v.passes(self.max_failure_rate)]
        if not ok:
            return None
        return min(ok, key=lambda v: (v.objective_s, v.worst_rate)).label

    def to_dict(self) -> dict:
        return {
            "plants": list(self.plants),
            "n": self.n,
            "seed": self.seed,
            "max_failure_rate": self.max_failure_rate,
            "specs": self.specs.to_dict(),
            "passing": self.passing(),
            "failing": self.failing(),
            "recommended": self.recommended,
            "candidates": {
                v.label: {
                    "loop": v.candidate.loop.to_dict(),
                    "note": v.candidate.note,
                    "passes": v.passes(self.max_failure_rate),
                    "objective_s": v.objective_s,
                    "plants": {p: j.to_dict() for p, j in v.on.items()},
                }
                for v in self.verdicts
            },
        }


def compare_candidates(
    candidates: Sequence[Candidate],
    *,
    n: int,
    seed: int,
    plants: Sequence[str] = VERDICT_PLANTS,
    max_failure_rate: float = 0.01,
    specs: PhysicalSpecs | None = None,
    profile: Profile | None = None,
    spread: SpreadSpec | None = None,
    settle_window_s: float = 10.0,
    workers: int | None = None,
    scheduler=None,
) -> Comparison:
    """Judge every candidate on every plant with the same ``n`` samples of ``seed``.

    Parameters
    ----------
    candidates : the loops (unique labels); each one's plant is replaced by each of ``plants``.
    n, seed : the Monte-Carlo sample (the sweep's sampler and default spread).
    plants : names of :data:`vsatctl.plant.PLANTS` (default :data:`VERDICT_PLANTS`).
    max_failure_rate : a candidate passes at or below this rate on every plant (a fraction).
    """
    if not candidates:
        raise ConfigError("compare_candidates needs at least one candidate")
    labels = [c.label for c in candidates]
    if len(set(labels)) != len(labels):
        raise ConfigError(f"candidate labels must be unique, got {labels}")
    if not plants:
        raise ConfigError("plants must name at least one plant")
    for p in plants:
        if p not in PLANTS:
            raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {p!r}")
    check_sample_size(n, seed)
    if not (is_number(max_failure_rate) and 0 < max_failure_rate < 1):
        raise ConfigError(
            f"max_failure_rate must be a fraction within 0..1 (exclusive), got {max_failure_rate!r}"
        )
    prof, specs, resolved = judging_setup(profile, specs, spread)
    out = []
    with chunk_mapper(workers, scheduler) as mapper:
        judge = Judge(prof, specs, resolved, mapper, settle_window_s, workers)
        for c in candidates:
            on = {}
            for p in plants:
                loop = replace(c.loop, plant=p)
                on[p] = Judgement(p, judge.sample(loop, n, seed), judge.moves(loop))
            out.append(CandidateVerdict(c, on))
    return Comparison(tuple(out), tuple(plants), n, seed, float(max_failure_rate), specs)


def sample_rows(
    loop: ResolvedLoop,
    indices: Sequence[int],
    *,
    n: int,
    seed: int,
    profile: Profile | None = None,
    spread: SpreadSpec | None = None,
) -> list[dict]:
    """The sampled parameters (plant, load, wind, move) of runs ``indices`` of a sample, as
    :func:`compare_candidates` drew them (to show what lies behind a worst case)."""
    prof = profile or load_profile()
    resolved = (spread or SpreadSpec()).resolve(prof)
    job = _job(loop, prof, n, seed, resolved, 10.0)
    rows = []
    for i in indices:
        if not (0 <= int(i) < n):
            raise ConfigError(f"run index must lie within 0..{n - 1}, got {i}")
        a = (int(i) // BLOCK) * BLOCK
        s = sample(job, a, min(a + BLOCK, n))
        k = int(i) - a
        rows.append({name: v[k].item() for name, v in s.items()})
    return rows


def worst_runs(j: Judgement, k: int = 2, metric: str = "overshoot_deg") -> list[int]:
    """The ``k`` failed runs with the largest ``metric`` (all runs when none failed)."""
    v = np.asarray(j.sample.metrics[metric], float)
    failed = j.sample.failed
    pool = np.flatnonzero(failed) if failed.any() else np.arange(v.size)
    key = np.where(np.isnan(v[pool]), math.inf, v[pool])
    return [int(i) for i in pool[np.argsort(-key, kind="stable")[:k]]]


__all__ = [
    "PLANT_WORDS",
    "VERDICT_PLANTS",
    "Candidate",
    "CandidateVerdict",
    "Comparison",
    "Judgement",
    "compare_candidates",
    "sample_rows",
    "worst_runs",
]
