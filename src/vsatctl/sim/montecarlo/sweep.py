"""Monte-Carlo robustness of a controller over the plant's uncertainty (issue 8).

:func:`run_montecarlo` samples ``n`` scenarios from a :class:`SpreadSpec` (by default the
thesis's inconclusive Mm, Ra and coulomb friction +/- 50 %, the dead zone +/- 30 %, a load of
0-14 kg, wind 0-15 m/s, start and target anywhere in the operating range), simulates them with
the batch simulator (by default the profile's ``[loop]``, as ``vsatctl montecarlo`` runs it,
with every hardware effect of the profile), and reports the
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

import math
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from itertools import islice

import numpy as np

from ...beam import BeamModel
from ...control.pid import ControllerSpec
from ...control.shaper import ShaperSpec
from ...control.trajectory import TrajectorySpec
from ...errors import ConfigError
from ...plant.disturbances import Disturbances
from ...plant.effects import HardwareEffects
from ...plant.params import free_speed_bits_s
from ...profile import Profile, load_profile
from ..kernel import step as K
from ..kernel.schema import METRIC_NAMES, NM, NSIG, P
from ..kernel.table import (
    PARAM_FIELDS,
    context_for,
    pack_columns,
    planned_move_s,
    planning_top_speed,
)
from ..run.batch import default_workers, set_metric_options, warm_up
from ..run.result import check_metric_options
from ..run.scenario import Scenario
from .checks import (
    PROFILE_LOOP,
    check_chunking,
    check_ranges,
    check_run,
    check_types,
    loop_defaults,
)
from .spread import (
    SAMPLED_PARAMS,
    FailureSpecs,
    Relative,
    SpreadSpec,
    Uniform,
    load_spread_file,
    param_json,
)
from .types import (
    JUDGED_AT,
    ChunkResult,
    FailureSummary,
    MetricSummary,
    MonteCarloJob,
    MonteCarloResult,
    job_profile,
    quantile_summary,
    wilson_ci95,
)

BLOCK = 256  # sampling unit: block b draws from SeedSequence([seed, b])
DEFAULT_CHUNK = 1024  # scenarios per chunk (a multiple of BLOCK)

#: The thesis's loop for a sweep (issue 8's default; the default now is the profile's [loop]):
#: the SF1200 effects with the thesis's correction gain 1.5 and gravity resolved through the
#: linkage (without it the moving mass Mm has no effect at all), PI 2.4/5, trapezoid 350/350.
MC_EFFECTS = HardwareEffects(correction=1.5, gravity="linkage")
MC_CONTROLLER = ControllerSpec("pi", kp=2.4, ki=5.0)
MC_TRAJECTORY = TrajectorySpec(350.0, 350.0)

#: The random dimensions, in the order of the uniform draws (fixed: adding a fixed value
#: never changes the others' samples).
#: plant parameters that became spreadable later draw after the rest (a seed's samples stay)
LATER_PARAMS = ("effective_mass_kg", "effective_damping_n_s_per_m", "thrust_constant_n_per_a",
                "noise_counts_sigma")  # fmt: skip
DIMS = (
    "start_bits",
    "target_bits",
    *(p for p in PARAM_FIELDS if p not in LATER_PARAMS),
    "load_kg",
    "load_at",
    "wind_m_s",
    "gust_m_s",
    *LATER_PARAMS,
)
#: per-scenario values kept for the summary (the rest is reduced inside the chunk)
KEPT = (
    "overshoot_deg",
    "overshoot_db",
    "final_error_deg",
    "final_error_db",
    "settling_abs_s",
    "inhibit_s",
    "overshoot_pct",
    "settling_time_s",
    "steady_state_error_bits",
    "peak_u_bits",
    "rise_time_s",
    "saturated_s",
    "residual_oscillation_bits",
    "peak_speed_bits_s",
    "boresight_overshoot_deg",
    "boresight_overshoot_db",
    "boresight_residual_deg",
    "boresight_residual_db",
    "boresight_settling_s",
    "peak_current_a",
    "winding_temp_rise_c",
    "move_bits",
    "windup",
    "score",
)
SUMMARY_METRICS = KEPT[:-3]
#: the pointing losses [dB] a worst case reports beside its metrics
DB_KEYS = ("overshoot_db", "final_error_db", "boresight_overshoot_db", "boresight_residual_db")


# --- chunks ---------------------------------------------------------------------------------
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


def move_time_s(
    job: MonteCarloJob, distance_bits: np.ndarray, profile: Profile, start_bits=None
) -> np.ndarray:
    """Planned duration of the moves: the trajectory's (the kernel's own
    :func:`~vsatctl.sim.kernel.table.planned_move_s`, an S-curve planned below the top speed
    along each move from ``start_bits``; without them from the middle of the range) and the
    shaper's, or, without a trajectory, the distance at the actuator's top speed c u_max K."""
    d = np.abs(np.asarray(distance_bits, float))
    tr = job.base.trajectory
    if tr is None:
        top = (
            profile.actuator.model_gain_c * profile.limits.u_max_bits * job.base.effects.correction
        )
        return d / top
    ctx = context_for(profile)
    if start_bits is None:
        start_bits = np.full(d.shape, 0.5 * sum(ctx.bits_range))
    start = np.asarray(start_bits, float)
    target = start + np.asarray(distance_bits, float)
    period = profile.controller.period_s
    return planned_move_s(tr, start, target, period, job.base.shaper,
                          planning_top_speed(ctx, job.base))  # fmt: skip


def run_chunk(job: MonteCarloJob, c: int) -> ChunkResult:
    """Sample, simulate and reduce chunk ``c`` (runs on a local thread or a Dask worker)."""
    warm_up()
    a, b = job.chunk_bounds(c)
    prof = job_profile(job)
    ctx = context_for(prof)
    s = sample(job, a, b)
    move = s["target_bits"] - s["start_bits"]
    if job.duration_s is not None:
        dur = np.full(b - a, float(job.duration_s))
    else:
        dur = np.round(move_time_s(job, move, prof, s["start_bits"]) + job.settle_window_s, 2)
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
        gust_seed=np.arange(a, b),  # each run its own gusts (Kaimal)
    )
    specs = job.specs  # resolved: every physical limit set
    set_metric_options(table, job.band_pct, band_deg=specs.settling_band_deg)
    # each run its own noise (a pure function of the sweep's seed and the run's index)
    table.F[:, P.NOISE_SEED] = float(job.seed % 2**20) * 2.0**32 + np.arange(a, b)
    out = np.full((b - a, NM), np.nan)
    n_max = int(table.n_steps.max())
    K.run_rows(table.F, table.S, table.fext, out, np.zeros((1, NSIG, 1)), n_max, False, True)
    m = {name: out[:, j] for j, name in enumerate(METRIC_NAMES)}
    band = np.maximum(job.band_pct / 100.0 * np.abs(move), 0.5)
    fails, score = specs.evaluate(m, band, boresight=job.base.plant == "flexible")
    beam = BeamModel.from_profile(prof)
    derived = {
        "final_error_deg": np.abs(m["final_error_deg"]),
        "overshoot_db": beam.loss_db(m["overshoot_deg"]),
        "final_error_db": beam.loss_db(m["final_error_deg"]),
        "boresight_overshoot_db": beam.loss_db(m["boresight_overshoot_deg"]),
        "boresight_residual_db": beam.loss_db(m["boresight_residual_deg"]),
        "steady_state_error_bits": np.abs(m["steady_state_error_bits"]),
        "move_bits": move,
        "windup": specs.windup(m).astype(float),
        "score": score,
    }
    kept = np.empty((b - a, len(KEPT)))
    for j, name in enumerate(KEPT):
        kept[:, j] = derived[name] if name in derived else m[name]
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
                "failed": [nm for j, nm in enumerate(specs.names) if fails[i, j]],
                "windup": bool(derived["windup"][i]),
                "params": params,
                "metrics": {
                    **{
                        name: bool(m[name][i]) if name == "settled" else float(m[name][i])
                        for name in METRIC_NAMES
                    },
                    **{k: float(derived[k][i]) for k in DB_KEYS},
                },
            }
        )
    return ChunkResult(c, a, kept, fails, worst)


def _run_chunks_local(job: MonteCarloJob, chunks: list[int], workers, collect) -> None:
    """Run the chunks on local threads, collecting each result as it completes."""
    warm_up()
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    if workers == 1 or len(chunks) == 1:
        for c in chunks:
            collect(run_chunk(job, c))
        return
    w = min(workers, len(chunks))
    # at most two chunks per thread in flight: a finished chunk's result is collected
    # and dropped before the next is submitted (memory does not grow with n)
    todo = iter(chunks)
    with ThreadPoolExecutor(max_workers=w) as pool:
        pending = {pool.submit(run_chunk, job, c) for c in islice(todo, 2 * w)}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                collect(f.result())
            pending |= {pool.submit(run_chunk, job, c) for c in islice(todo, len(finished))}
            del finished, f


def _collect_chunks(
    job: MonteCarloJob, *, workers, scheduler, retries: int, progress
) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """Run every chunk of ``job`` (locally or on ``scheduler``) and gather the kept metrics,
    the failures and the ``n_worst`` worst cases."""
    n = job.n
    kept = np.empty((n, len(KEPT)))
    fails = np.zeros((n, len(job.specs.names)), dtype=bool)
    worst: list[dict] = []
    done = 0

    def collect(res: ChunkResult) -> None:
        nonlocal done, worst
        a = res.start
        kept[a : a + res.kept.shape[0]] = res.kept
        fails[a : a + res.fails.shape[0]] = res.fails
        worst = sorted(worst + res.worst, key=lambda w: (-w["score"], w["index"]))[: job.n_worst]
        done += res.kept.shape[0]
        if progress is not None:
            progress(done, n)

    chunks = list(range(job.n_chunks))
    if scheduler is not None:
        from .distributed import run_chunks

        run_chunks(scheduler, job, chunks, collect, retries=retries)
    else:
        _run_chunks_local(job, chunks, workers, collect)
    return kept, fails, worst


def _failure_summary(
    fails: np.ndarray, specs: FailureSpecs, n: int, boresight: bool = False
) -> FailureSummary:
    """The failures in all and by spec (``boresight``: judged where the beam points)."""
    failed = fails.any(axis=1)
    count = int(np.count_nonzero(failed))
    return FailureSummary(
        count=int(np.count_nonzero(failed)),
        rate=float(np.count_nonzero(failed) / n),
        by_spec={
            **{name: int(np.count_nonzero(fails[:, j])) for j, name in enumerate(specs.names)},
            "any": int(np.count_nonzero(failed)),
        },
        specs=specs.to_dict(),
        rate_ci95=wilson_ci95(count, n) if n else (math.nan, math.nan),
        judged_at=JUDGED_AT[1] if boresight else JUDGED_AT[0],
    )


def _config(job: MonteCarloJob, prof: Profile, settle_window_s, band_pct) -> dict:
    """The result's configuration (its JSON's ``config``)."""
    base = job.base
    return {
        "controller": base.controller.to_dict(),
        "trajectory": None if base.trajectory is None else base.trajectory.to_dict(),
        "shaper": None if base.shaper is None else base.shaper.to_dict(),
        "plant": base.plant,
        "effects": base.effects.to_dict(),
        "duration_s": job.duration_s,
        "settle_window_s": settle_window_s,
        "band_pct": band_pct,
        # the threshold of the summary's inhibit_s (the profile's [specs])
        "transmit_inhibit_deg": prof.specs.transmit_inhibit_deg,
        # the actuator's physical maximum speed, beside the summary's peak_speed_bits_s
        "free_speed_bits_s": free_speed_bits_s(prof, base.effects.correction),
        "spread": {k: param_json(v) for k, v in job.spread.items()},
        "profile": prof.name,
    }


def run_montecarlo(
    n: int,
    *,
    controller: ControllerSpec | str = PROFILE_LOOP,
    trajectory: TrajectorySpec | str | None = PROFILE_LOOP,
    plant: str = PROFILE_LOOP,
    effects: HardwareEffects | str = PROFILE_LOOP,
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
    gust_model: str = "sine",
    band_pct: float = 2.0,
    n_worst: int = 5,
    chunk_size: int = DEFAULT_CHUNK,
    retries: int = 2,
    progress: Callable[[int, int], None] | None = None,
    shaper: ShaperSpec | str | None = PROFILE_LOOP,
) -> MonteCarloResult:
    """Simulate ``n`` sampled scenarios of one controller and summarise its robustness.

    Every scenario is a move between sampled start and target positions [BITS] under sampled
    plant parameters, load and wind (``spread``); the loop under test is the same in all.

    Parameters
    ----------
    n : int
        Number of scenarios (1 .. 10 000 000).
    controller : ControllerSpec or "profile", optional
        The control law; "profile" (default) is the profile's ``[loop]`` (what ``vsatctl
        montecarlo`` runs with no loop options; built in: the beyond-PI loop).  The thesis's
        loop: ``MC_CONTROLLER``, ``MC_TRAJECTORY``, ``plant="nonlinear"``, ``MC_EFFECTS``,
        ``shaper=None``.
    trajectory : TrajectorySpec, None or "profile", optional
        The reference trajectory (None: a step to the target; default "profile").
    plant : {"actuator", "linearized", "nonlinear", "flexible", "profile"}, optional
        The plant model (default "profile").
    effects : HardwareEffects or "profile", optional
        The hardware effects (default "profile").
    spread : SpreadSpec, optional
        What varies and how (default: issue 8's uncertainty, ``SpreadSpec()``).
    specs : FailureSpecs, optional
        The stated specs a run fails (default: the physical specs of the profile's
        ``[specs]``, to which any limit given here is added).
    seed : int, optional
        Random seed (>= 0; default 0).  The result depends on ``seed`` and ``n`` only (not on
        workers, chunks or cluster).
    workers : int, optional
        Local threads (1..256; default: the available cores).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``"tcp://host:8786"``) or a client: the chunks run on that
        cluster (see :mod:`.distributed`).  Default None: local threads.
    profile : Profile, optional
        The antenna profile (default: the built-in one): the nominal plant, the ``[loop]``
        and ``[specs]``.
    duration_s : float, optional
        Fixed simulated time per run [s] (0..3600, exclusive of 0).  Default None: each run's
        planned move time plus ``settle_window_s``.
    settle_window_s : float, optional
        Time simulated after the planned move [s] (0..600, exclusive of 0; default 10).
    plant_dt_s : float, optional
        Plant integration step [s] (as :class:`Scenario`; default None: the plant's own).
    gust_period_s : float, optional
        Period of the sampled gusts [s] (0.05..3600; default 4).
    gust_model : {"sine", "kaimal"}, optional
        The sampled gusts' model (default "sine"; "kaimal": turbulence of sigma gust_m_s, each
        run its own seed).
    band_pct : float, optional
        Relative settling band [% of the move] (0..50, exclusive of 0; default 2).
    n_worst : int, optional
        How many worst cases to report (0..1000; default 5).
    chunk_size : int, optional
        Scenarios per chunk (>= 1, rounded up to a multiple of 256; default 1024).
    retries : int, optional
        Dask only: resubmissions of a chunk whose task failed (a chunk on a worker that was
        lost is rescheduled by Dask itself); default 2.
    progress : callable, optional
        ``progress(done, n)`` as chunks complete.
    shaper : ShaperSpec, None or "profile", optional
        An input shaper on the reference (None: none; default "profile").

    Returns
    -------
    MonteCarloResult
        Per metric the distribution (min, p50, p95, max; ``summary``), the failures against
        ``specs`` in all and by spec, the number of runs whose peak calculated output
        exceeds ``specs.windup_u_bits`` (``windup``; reported, not failed), the worst
        cases with the parameters that reproduce them
        (:meth:`~MonteCarloResult.worst_scenario`), the configuration and the
        per-scenario ``values``.

    Raises
    ------
    ConfigError
        A setting of the wrong type or out of its range.

    Examples
    --------
    >>> r = run_montecarlo(64, seed=1)
    >>> d = r.to_dict()
    >>> d["n"], {"summary", "failures", "worst", "band_pct"} <= set(d)
    (64, True)
    """
    t0 = time.perf_counter()
    check_run(n, seed, profile)
    prof = profile or load_profile()
    given = {"controller": controller, "trajectory": trajectory, "plant": plant,
             "effects": effects, "shaper": shaper}  # fmt: skip
    controller, trajectory, plant, effects, shaper = loop_defaults(prof, given)
    check_ranges(plant, settle_window_s, band_pct, workers, n_worst)
    check_types(controller, effects, spread, specs, shaper, trajectory)
    check_chunking(chunk_size, duration_s)
    spread = spread or SpreadSpec()
    specs = (specs or FailureSpecs()).resolve(prof)
    check_metric_options(band_pct, band_deg=specs.settling_band_deg)  # before any chunk runs
    base = Scenario(
        controller=controller,
        trajectory=trajectory,
        plant=plant,
        effects=effects,
        duration_s=duration_s or 15.0,
        plant_dt_s=plant_dt_s,
        disturbances=Disturbances(gust_period_s=gust_period_s, gust_model=gust_model),
        shaper=shaper,
    )
    job = MonteCarloJob(
        n=n,
        seed=seed,
        base=base,
        spread=spread.resolve(prof),
        specs=specs,
        profile_json=prof.model_dump_json(),
        duration_s=duration_s,
        settle_window_s=float(settle_window_s),
        band_pct=float(band_pct),
        n_worst=n_worst,
        chunk_size=max(BLOCK, -(-int(chunk_size) // BLOCK) * BLOCK),
    )
    kept, fails, worst = _collect_chunks(
        job, workers=workers, scheduler=scheduler, retries=retries, progress=progress
    )
    values = {name: kept[:, j] for j, name in enumerate(KEPT)}
    return MonteCarloResult(
        n=n,
        seed=seed,
        summary={name: quantile_summary(values[name]) for name in SUMMARY_METRICS},
        failures=_failure_summary(fails, specs, n, job.base.plant == "flexible"),
        windup=int(np.count_nonzero(values["windup"])),
        worst=tuple(worst),
        config=_config(job, prof, settle_window_s, band_pct),
        values=values,
        job=job,
        elapsed_s=time.perf_counter() - t0,
    )


__all__ = [
    "FailureSummary",
    "MetricSummary",
    "MC_CONTROLLER",
    "MC_EFFECTS",
    "MC_TRAJECTORY",
    "PROFILE_LOOP",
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
