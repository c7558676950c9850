"""Judge one loop: its time to transmit on the representative moves and its Monte-Carlo
failure rate against the physical specs.

The Monte-Carlo samples come from the sweep's own sampler (:func:`vsatctl.sim.montecarlo.sweep.
sample`: the default spread of issue 8, drawn from the seed and the block position), so
every candidate of a tuning run sees the same plants, loads, winds and moves (common random
numbers), and a sample depends on the seed only, never on the workers or where a chunk ran.
Each chunk is simulated by :func:`vsatctl.sim.run.batch.simulate_batch` with its time series and
judged by :func:`vsatctl.design.specs.evaluate_series` on the true position of the dish;
only the compact per-move metrics come back (they travel from Dask workers too).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..kinematics import ElevationLinkage
from ..loop import ResolvedLoop
from ..plant.disturbances import Disturbances
from ..profile import Profile, load_profile
from ..sim.montecarlo.checks import check_sample_size
from ..sim.montecarlo.sweep import (
    BLOCK,
    MC_EFFECTS,
    SAMPLED_PARAMS,
    FailureSpecs,
    MonteCarloJob,
    SpreadSpec,
    move_time_s,
    sample,
)
from ..sim.montecarlo.types import wilson_ci95
from ..sim.run.batch import simulate_batch
from ..sim.run.scenario import Scenario
from .space import BASELINE
from .specs import PhysicalSpecs, SpecEvaluation, evaluate_series

#: the thesis's loop with the sweep's own effects (``vsatctl montecarlo``'s default: no
#: computational delay), the default of :func:`run_physical_montecarlo`
SWEEP_BASELINE = replace(BASELINE, effects=MC_EFFECTS)

#: The representative moves of the objective [deg]: small (2 deg) and large, up and down, at
#: low, mid and high elevation, on the nominal plant.
REPRESENTATIVE_MOVES_DEG: tuple[tuple[float, float], ...] = (
    (20.0, 22.0),
    (22.0, 20.0),
    (60.0, 62.0),
    (62.0, 60.0),
    (105.0, 107.0),
    (107.0, 105.0),
    (15.0, 60.0),
    (60.0, 15.0),
    (60.0, 110.0),
    (110.0, 60.0),
)
#: series rows per kernel call (bounds the memory: rows x 9 signals x samples doubles)
SERIES_CHUNK = 128
#: metrics a Monte-Carlo chunk sends back
KEPT = (
    "final_error_deg",
    "final_error_db",
    "overshoot_deg",
    "overshoot_db",
    "time_to_transmit_s",
    "inhibit_s",
    "settling_abs_s",
    "settling_after_plan_s",
    "peak_u_bits",
)


def _job(loop: ResolvedLoop, profile: Profile, n: int, seed: int, spread: dict,
         settle_window_s: float):  # fmt: skip
    return MonteCarloJob(
        n=n,
        seed=seed,
        base=Scenario.from_loop(loop),
        spread=spread,
        specs=FailureSpecs(),
        profile_json=profile.model_dump_json(),
        duration_s=None,
        settle_window_s=float(settle_window_s),
        band_pct=2.0,
        n_worst=0,
        chunk_size=BLOCK,
    )


def plan_s(loop: ResolvedLoop, profile: Profile, distance_bits, start_bits=None) -> np.ndarray:
    """Planned duration of moves under ``loop`` [s] (the sweep's definition), from
    ``start_bits`` (default: the middle of the range)."""
    job = _job(loop, profile, 1, 0, {}, 1.0)
    d = np.asarray(distance_bits, float)
    return np.asarray(move_time_s(job, d, profile, start_bits), dtype=float)


def _run(loop: ResolvedLoop, profile: Profile, rows: dict, settle_window_s: float, specs,
         workers=1):  # fmt: skip
    """Simulate and judge moves given as columns (start_bits, target_bits, and optionally
    the sampled plant parameters and disturbances)."""
    start, target = rows["start_bits"], rows["target_bits"]
    n = start.size
    plan = plan_s(loop, profile, target - start, start)
    dur = np.clip(np.round(plan + settle_window_s, 2), profile.controller.period_s, 3600.0)
    has_params = "coulomb_n" in rows
    scs, prm = [], []
    for i in range(n):
        dist = (
            Disturbances(
                load_kg=float(rows["load_kg"][i]),
                load_at=str(rows["load_at"][i]),
                wind_m_s=float(rows["wind_m_s"][i]),
                gust_m_s=float(rows["gust_m_s"][i]),
            )
            if has_params
            else Disturbances()
        )
        scs.append(
            Scenario.from_loop(
                loop,
                start_bits=float(start[i]),
                target_bits=float(target[i]),
                duration_s=float(dur[i]),
                disturbances=dist,
            )
        )
        if has_params:
            prm.append({k: float(rows[k][i]) for k in SAMPLED_PARAMS})
    parts = []
    linkage = ElevationLinkage(profile)
    bpm = linkage.units.bits_per_m
    for a in range(0, n, SERIES_CHUNK):
        b = min(a + SERIES_CHUNK, n)
        r = simulate_batch(
            scs[a:b],
            profile,
            params=prm[a:b] if has_params else None,
            series=True,
            workers=workers,
            chunk_size=SERIES_CHUNK,
        )
        parts.append(
            evaluate_series(
                r.series["stroke_m"] * bpm,
                start[a:b],
                target[a:b],
                dt_s=r.period_s,
                specs=specs,
                linkage=linkage,
                u_calculated_bits=r.series["u_calculated_bits"],
                plan_end_s=plan[a:b],
            )
        )
    return _concat(parts), dur


def _concat(parts: Sequence[SpecEvaluation]) -> SpecEvaluation:
    if len(parts) == 1:
        return parts[0]
    return SpecEvaluation(
        metrics={k: np.concatenate([p.metrics[k] for p in parts]) for k in parts[0].metrics},
        fails=np.concatenate([p.fails for p in parts]),
        names=parts[0].names,
        windup=np.concatenate([p.windup for p in parts]),
    )


@dataclass(frozen=True)
class MovesOutcome:
    """The loop on the representative moves (nominal plant)."""

    moves_deg: tuple[tuple[float, float], ...]
    evaluation: SpecEvaluation
    duration_s: np.ndarray

    @property
    def objective_s(self) -> float:
        """Mean time to transmit; a move that never transmits counts as twice its run."""
        t = self.evaluation.metrics["time_to_transmit_s"]
        return float(np.mean(np.where(np.isnan(t), 2.0 * self.duration_s, t)))

    def to_dict(self) -> dict:
        m = self.evaluation.metrics
        rows = []
        for i, (a, b) in enumerate(self.moves_deg):
            row = {"start_deg": a, "target_deg": b}
            for k in ("time_to_transmit_s", "settling_abs_s", "overshoot_deg", "final_error_deg"):
                v = float(m[k][i])
                row[k] = None if math.isnan(v) else v
            row["failed"] = [
                n for j, n in enumerate(self.evaluation.names) if self.evaluation.fails[i, j]
            ]
            rows.append(row)
        return {"objective_s": self.objective_s, "moves": rows}


def evaluate_moves(
    loop: ResolvedLoop,
    profile: Profile,
    specs: PhysicalSpecs,
    *,
    moves_deg: Sequence[tuple[float, float]] = REPRESENTATIVE_MOVES_DEG,
    settle_window_s: float = 10.0,
    workers: int = 1,
) -> MovesOutcome:
    """Simulate the representative moves on the nominal plant and judge them."""
    lk = ElevationLinkage(profile)
    start = np.rint([float(lk.bits_from_elevation(a)) for a, _ in moves_deg])
    target = np.rint([float(lk.bits_from_elevation(b)) for _, b in moves_deg])
    ev, dur = _run(
        loop,
        profile,
        {"start_bits": start, "target_bits": target},
        settle_window_s,
        specs,
        workers,
    )
    return MovesOutcome(tuple(tuple(m) for m in moves_deg), ev, dur)


@dataclass(frozen=True)
class ChunkTask:
    """One Monte-Carlo chunk of one loop (picklable: it travels to Dask workers)."""

    loop: ResolvedLoop
    profile: Profile
    specs: PhysicalSpecs
    spread: dict
    seed: int
    n: int
    a: int
    b: int
    settle_window_s: float


@dataclass(frozen=True)
class ChunkOutcome:
    a: int
    fails: np.ndarray
    windup: np.ndarray
    metrics: dict[str, np.ndarray]


def run_chunk_task(task: ChunkTask) -> ChunkOutcome:
    """Sample, simulate and judge one chunk."""
    job = _job(task.loop, task.profile, task.n, task.seed, task.spread, task.settle_window_s)
    s = sample(job, task.a, task.b)
    ev, _ = _run(task.loop, task.profile, s, task.settle_window_s, task.specs)
    return ChunkOutcome(
        task.a, ev.fails, ev.windup, {k: ev.metrics[k] for k in KEPT if k in ev.metrics}
    )


@dataclass(frozen=True)
class SampleOutcome:
    """A loop's Monte-Carlo against the physical specs."""

    n: int
    seed: int
    names: tuple[str, ...]
    fails: np.ndarray
    windup: np.ndarray
    metrics: dict[str, np.ndarray]

    @property
    def failed(self) -> np.ndarray:
        return self.fails.any(axis=1)

    @property
    def count(self) -> int:
        return int(np.count_nonzero(self.failed))

    @property
    def rate(self) -> float:
        return self.count / self.n

    def by_spec(self) -> dict[str, int]:
        out = {n: int(np.count_nonzero(self.fails[:, j])) for j, n in enumerate(self.names)}
        out["any"] = self.count
        return out

    def summary(self) -> dict:
        """min / p50 / p95 / max per metric (|final error|); a run that never reached a value
        sorts last, and a quantile it decides is None ("not reached")."""
        out = {}
        for k, v in self.metrics.items():
            x = np.where(np.isnan(v), np.inf, np.abs(v) if k.startswith("final_error") else v)
            with np.errstate(invalid="ignore"):  # inf - inf between two unreached runs
                q = np.quantile(x, [0.0, 0.5, 0.95, 1.0])
            vals = [float(y) if np.isfinite(y) else None for y in q]
            out[k] = dict(zip(("min", "p50", "p95", "max"), vals, strict=True))
            out[k]["not_reached"] = int(np.count_nonzero(np.isnan(v)))
        return out

    def to_dict(self, specs: PhysicalSpecs | None = None) -> dict:
        """``failures`` (count, rate, its Wilson 95 % interval, ``by_spec`` with ``any``),
        ``windup`` (runs whose calculated input exceeded the windup level: reported, not
        failed) and ``summary`` (per metric, in deg, dB and s)."""
        f = {
            "count": self.count,
            "rate": self.rate,
            "rate_ci95": list(wilson_ci95(self.count, self.n)),
            "by_spec": self.by_spec(),
        }
        if specs is not None:
            f["specs"] = specs.describe()
        return {
            "n": self.n,
            "seed": self.seed,
            "failures": f,
            "windup": int(np.count_nonzero(self.windup)),
            "summary": self.summary(),
        }


MapFn = Callable[[Callable, list], list]


def evaluate_sample(
    loop: ResolvedLoop,
    profile: Profile,
    specs: PhysicalSpecs,
    *,
    n: int,
    seed: int,
    spread: dict,
    mapper: MapFn,
    settle_window_s: float = 10.0,
) -> SampleOutcome:
    """The loop on ``n`` Monte-Carlo samples of ``seed`` (``spread``: a resolved
    :class:`~vsatctl.sim.montecarlo.sweep.SpreadSpec`); ``mapper(fn, tasks)`` runs the chunks
    (threads or Dask) and returns their outcomes in order."""
    tasks = [
        ChunkTask(loop, profile, specs, spread, seed, n, a, min(a + BLOCK, n), settle_window_s)
        for a in range(0, n, BLOCK)
    ]
    outs = mapper(run_chunk_task, tasks)
    outs = sorted(outs, key=lambda o: o.a)
    return SampleOutcome(
        n=n,
        seed=seed,
        names=specs.names,
        fails=np.concatenate([o.fails for o in outs]),
        windup=np.concatenate([o.windup for o in outs]),
        metrics={k: np.concatenate([o.metrics[k] for o in outs]) for k in outs[0].metrics},
    )


def judging_setup(
    profile: Profile | None, specs: PhysicalSpecs | None, spread: SpreadSpec | None
) -> tuple[Profile, PhysicalSpecs, dict]:
    """The profile, the specs and the resolved spread a judgement runs with (the defaults for
    those not given).

    Parameters
    ----------
    profile : Profile or None
        The antenna profile (None: the built-in one).
    specs : PhysicalSpecs or None
        The physical specs (None: the profile's ``[specs]``).
    spread : SpreadSpec or None
        What varies (None: the Monte-Carlo's default spread).

    Returns
    -------
    tuple
        (profile, specs, the spread resolved against the profile).
    """
    prof = profile or load_profile()
    return prof, specs or PhysicalSpecs.from_profile(prof), (spread or SpreadSpec()).resolve(prof)


@dataclass(frozen=True)
class Judge:
    """Judges loops with one profile, specs, resolved spread, chunk mapper and settle window:
    :meth:`sample` is :func:`evaluate_sample`, :meth:`moves` :func:`evaluate_moves`.

    Parameters
    ----------
    profile : Profile
        The antenna profile.
    specs : PhysicalSpecs
        The physical specs.
    spread : dict
        The resolved spread (:func:`judging_setup`).
    mapper : callable
        ``mapper(fn, tasks)`` (:func:`~vsatctl.design.parallel.chunk_mapper`).
    settle_window_s : float
        Time simulated after the planned move [s].
    workers : int or None
        Local threads of the moves (None: 1).
    """

    profile: Profile
    specs: PhysicalSpecs
    spread: dict
    mapper: MapFn
    settle_window_s: float
    workers: int | None

    def sample(self, loop: ResolvedLoop, n: int, seed: int) -> SampleOutcome:
        """The Monte-Carlo sample of ``n`` scenarios of ``seed`` (:func:`evaluate_sample`).

        Parameters
        ----------
        loop : ResolvedLoop
            The loop judged.
        n : int
            Samples.
        seed : int
            Random seed.

        Returns
        -------
        SampleOutcome
        """
        return evaluate_sample(
            loop,
            self.profile,
            self.specs,
            n=n,
            seed=seed,
            spread=self.spread,
            mapper=self.mapper,
            settle_window_s=self.settle_window_s,
        )

    def moves(
        self,
        loop: ResolvedLoop,
        moves_deg: Sequence[tuple[float, float]] = REPRESENTATIVE_MOVES_DEG,
    ) -> MovesOutcome:
        """The representative moves (:func:`evaluate_moves`).

        Parameters
        ----------
        loop : ResolvedLoop
            The loop judged.
        moves_deg : sequence of (float, float), optional
            (start, target) elevations [deg] (default :data:`REPRESENTATIVE_MOVES_DEG`).

        Returns
        -------
        MovesOutcome
        """
        return evaluate_moves(
            loop,
            self.profile,
            self.specs,
            moves_deg=moves_deg,
            settle_window_s=self.settle_window_s,
            workers=1 if self.workers is None else self.workers,
        )


def run_physical_montecarlo(
    n: int,
    *,
    loop: ResolvedLoop = SWEEP_BASELINE,
    seed: int = 0,
    specs: PhysicalSpecs | None = None,
    profile: Profile | None = None,
    spread: SpreadSpec | None = None,
    settle_window_s: float = 10.0,
    workers: int | None = None,
    scheduler=None,
) -> SampleOutcome:
    """A Monte-Carlo of ``loop`` (default: the thesis's, with the sweep's effects) judged
    against the physical specs:
    the same samples as ``run_montecarlo(n, seed=seed)`` (its sampler, its default spread),
    failures per spec and "any", and the distributions in deg and dB.

    Examples
    --------
    >>> r = run_physical_montecarlo(256, seed=1)
    >>> sorted(r.to_dict()["failures"]["by_spec"])[:2]
    ['any', 'final_error']
    """
    from .parallel import chunk_mapper

    check_sample_size(n, seed)
    prof, specs, resolved = judging_setup(profile, specs, spread)
    with chunk_mapper(workers, scheduler) as mapper:
        return Judge(prof, specs, resolved, mapper, settle_window_s, workers).sample(loop, n, seed)


__all__ = [
    "REPRESENTATIVE_MOVES_DEG",
    "SWEEP_BASELINE",
    "ChunkTask",
    "Judge",
    "MovesOutcome",
    "SampleOutcome",
    "evaluate_moves",
    "evaluate_sample",
    "plan_s",
    "run_chunk_task",
    "run_physical_montecarlo",
    "wilson_ci95",
]
