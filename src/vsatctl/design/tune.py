"""Robust automatic design of the elevation loop (``vsatctl tune``, issue 15).

The objective is the mean time to transmit over the representative moves
(:data:`~vsatctl.design.evaluate.REPRESENTATIVE_MOVES_DEG`, nominal plant), minimised subject
to the Monte-Carlo failure rate against the physical specs (:mod:`.specs`) being at most
``max_failure_rate`` on ``n`` samples of the default spread (nonlinear plant, every hardware
effect, gravity through the linkage, correction 1.5).  Every candidate sees the same samples
(common random numbers), so two candidates differ by their loops, not by their luck.

The optimiser is Optuna's TPE sampler with its constraint handling (c-TPE): it is well kept,
handles the conditional space (a derivative gain exists only for PID kinds, trajectory limits
only with a trajectory) natively, and with a seed and sequential trials it is deterministic,
so the same command gives the same result.  (scipy.optimize has no method for a mixed,
conditional, noisy-but-deterministic black box under a constraint; differential evolution
would need several times the budget.)  The thesis's loop is the first trial and the beyond-PI
loop (:func:`~vsatctl.design.space.beyond_pi_loop`: the profile's ``[loop]`` when it has
beyond-PI blocks, else the issue-14 loop) the second, so the optimiser starts from a loop that
is known to pass and the search has a feasible point from its second trial.

The winner is the feasible trial with the lowest objective; it is re-verified on a fresh,
larger sample (a different seed stream), with the Wilson score 95 % interval of its failure
rate (scipy.stats.binomtest; Wilson rather than Clopper-Pearson because it is not
conservative by construction and its coverage is close to 95 % at small rates).  If the
winner fails its verification, the next feasible trials are verified, up to
``max_verifications`` in all.  The baseline (the thesis's loop) is judged on the same moves
and the same verification sample.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError, is_number
from ..fileio import write_text_atomic
from ..loop import ResolvedLoop, loop_from_section
from ..plant import PLANTS
from ..profile import Loop, Profile, load_profile
from ..sim.montecarlo.sweep import SpreadSpec
from .evaluate import (
    REPRESENTATIVE_MOVES_DEG,
    Judge,
    MovesOutcome,
    SampleOutcome,
    judging_setup,
    wilson_ci95,
)
from .parallel import chunk_mapper
from .space import (
    BASELINE_PARAMS,
    Dim,
    beyond_pi_loop,
    loop_from_params,
    params_from_loop,
    search_space,
)
from .specs import PhysicalSpecs

DEFAULT_BUDGET = 200
DEFAULT_N = 1000
DEFAULT_VERIFY_N = 20_000
DEFAULT_MAX_FAILURE_RATE = 0.01

Progress = Callable[[str, int, int], None]


# --- results ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trial:
    """One evaluated candidate (rates on the tuning sample)."""

    number: int
    params: dict
    loop: ResolvedLoop
    objective_s: float
    failure_rate: float
    by_spec: dict

    def feasible(self, limit: float) -> bool:
        return self.failure_rate <= limit

    def to_dict(self, limit: float) -> dict:
        return {
            "number": self.number,
            "objective_s": self.objective_s,
            "failure_rate": self.failure_rate,
            "feasible": self.feasible(limit),
            "by_spec": self.by_spec,
            "params": self.params,
            "label": self.loop.label(),
        }


@dataclass(frozen=True)
class Verified:
    """A loop on the representative moves and on the verification sample."""

    loop: ResolvedLoop
    moves: MovesOutcome
    sample: SampleOutcome

    @property
    def ci95(self) -> tuple[float, float]:
        return wilson_ci95(self.sample.count, self.sample.n)

    def to_dict(self) -> dict:
        return {
            "loop": self.loop.to_dict(),
            "label": self.loop.label(),
            "objective_s": self.moves.objective_s,
            "failure_rate": self.sample.rate,
            "failure_rate_ci95": list(self.ci95),
            "by_spec": self.sample.by_spec(),
            "windup": int(self.sample.windup.sum()),
            "summary": self.sample.summary(),
            "moves": self.moves.to_dict()["moves"],
        }


@dataclass(frozen=True)
class TuneResult:
    """The outcome of a tuning run; ``to_dict()`` is the CLI's JSON."""

    winner: Verified
    winner_trial: int
    feasible: bool
    verified: bool
    baseline: Verified
    trials: tuple[Trial, ...]
    verifications: tuple[dict, ...]
    config: dict

    @property
    def limit(self) -> float:
        return self.config["max_failure_rate"]

    def pareto(self) -> list[Trial]:
        """Trials no other trial beats on both time and failure rate (by objective)."""
        pts = sorted(self.trials, key=lambda t: (t.objective_s, t.failure_rate, t.number))
        front, best_rate = [], math.inf
        for t in pts:
            if t.failure_rate < best_rate:
                front.append(t)
                best_rate = t.failure_rate
        return front

    def to_dict(self) -> dict:
        w, b = self.winner.to_dict(), self.baseline.to_dict()
        # an improvement is claimed only for a winner that met the failure limit on its
        # fresh verification sample
        gain = (
            100.0 * (1.0 - w["objective_s"] / b["objective_s"])
            if b["objective_s"] and self.verified
            else None
        )
        return {
            "objective": "mean time to transmit over the representative moves [s]",
            "objective_s": w["objective_s"],
            "failure_rate": w["failure_rate"],
            "failure_rate_ci95": w["failure_rate_ci95"],
            "ci_method": "wilson",
            "max_failure_rate": self.limit,
            "feasible": self.feasible,
            "verified": self.verified,
            "improvement_pct": gain,
            "loop": w["loop"],
            "label": w["label"],
            "winner_trial": self.winner_trial,
            "by_spec": w["by_spec"],
            "windup": w["windup"],
            "summary": w["summary"],
            "moves": w["moves"],
            "verifications": list(self.verifications),
            "trials": [t.to_dict(self.limit) for t in self.trials],
            "pareto": [
                {
                    "number": t.number,
                    "objective_s": t.objective_s,
                    "failure_rate": t.failure_rate,
                    "label": t.loop.label(),
                    "loop": t.loop.to_dict(),
                }
                for t in self.pareto()
            ],
            "baseline": b,
            **self.config,
        }


# --- the search ------------------------------------------------------------------------------
def _suggest(trial, space: tuple[Dim, ...]) -> dict:
    params: dict = {}
    for d in space:
        if not d.applies(params):
            continue
        if d.choices is not None:
            params[d.name] = trial.suggest_categorical(d.name, list(d.choices))
        else:
            params[d.name] = trial.suggest_float(d.name, d.low, d.high, log=d.log)
    return params


def seeds(profile: Profile, space: tuple[Dim, ...]) -> list[dict]:
    """The trials enqueued before the sampler's own: the thesis's loop, then the beyond-PI
    loop (its point in ``space``; rows ``space`` lacks are left out)."""
    names = {d.name for d in space}
    base = {k: v for k, v in BASELINE_PARAMS.items() if k in names}
    beyond = params_from_loop(beyond_pi_loop(profile), space=space)
    return [base] + ([beyond] if beyond != base else [])


def _check_int(name: str, v, lo: int, hi: int) -> int:
    if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
        raise ConfigError(f"{name} must be an integer within {lo}..{hi}, got {v!r}")
    return v


def _check_tune_args(budget, seed, n, verify_n, max_verifications, max_failure_rate,
                     settle_window_s, plant) -> None:
    """:func:`tune`'s settings within their ranges (ConfigError when not)."""
    _check_int("budget", budget, 1, 10_000)
    _check_int("seed", seed, 0, 2**31 - 1)
    _check_int("n", n, 1, 1_000_000)
    _check_int("verify_n", verify_n, 1, 10_000_000)
    _check_int("max_verifications", max_verifications, 1, 100)
    if not (is_number(max_failure_rate) and 0 < max_failure_rate < 1):
        raise ConfigError(
            f"max_failure_rate must be a fraction within 0..1 (exclusive), got {max_failure_rate!r}"
        )
    if not (is_number(settle_window_s) and 0 < settle_window_s <= 600):
        raise ConfigError(f"settle_window_s must be within 0..600 s, got {settle_window_s!r}")
    if plant not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {plant!r}")


def _optuna():
    """Optuna, quiet (ConfigError when it is missing).  Errors only: its "Trial failed"
    warning carries the traceback of whatever ended the trial — Ctrl-C or SIGTERM too —, and
    vsatctl reports that itself in one line."""
    try:
        import optuna
    except ImportError:  # pragma: no cover - a dependency of vsatctl
        raise ConfigError("vsatctl tune needs optuna: pip install optuna") from None
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    return optuna


def _search(optuna, objective, *, seed: int, budget: int, prof: Profile, space) -> None:
    """Run the TPE study on ``objective``: the seeds first, then ``budget`` trials in all."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna's ExperimentalWarning (constraints, group)
        sampler = optuna.samplers.TPESampler(
            seed=seed,
            multivariate=True,
            group=True,
            n_startup_trials=max(5, min(20, budget // 5)),
            constraints_func=lambda t: (t.user_attrs["constraint"],),
        )
        study = optuna.create_study(direction="minimize", sampler=sampler)
        for point in seeds(prof, space):
            study.enqueue_trial(point)
        study.optimize(objective, n_trials=budget, n_jobs=1, catch=())


def _verify(records: list[Trial], verify, *, max_failure_rate: float, max_verifications: int,
            progress: Progress | None):
    """Re-verify the best trials on the fresh sample (``verify(loop)``): the first feasible
    one that stays within the limit wins, else the lowest verified failure rate.  Returns
    (feasible trials, winner, its trial number, verified, the verifications, steps)."""
    feasible = sorted(
        (t for t in records if t.feasible(max_failure_rate)),
        key=lambda t: (t.objective_s, t.number),
    )
    # no feasible trial: the lowest failure rate is the best there is (reported as such)
    ranked = feasible or sorted(records, key=lambda t: (t.failure_rate, t.objective_s))
    tries = ranked[:max_verifications] if feasible else ranked[:1]
    steps = len(tries) + 1
    verifications: list[dict] = []
    winner = winner_trial = None
    verified = False
    for done, t in enumerate(tries, start=1):
        v = verify(t.loop)
        if progress is not None:
            progress("verify", done, steps)
        verifications.append(
            {
                "trial": t.number,
                "failure_rate": v.sample.rate,
                "failure_rate_ci95": list(v.ci95),
            }
        )
        if winner is None or v.sample.rate < winner.sample.rate:
            winner, winner_trial = v, t.number
        if feasible and v.sample.rate <= max_failure_rate:
            winner, winner_trial, verified = v, t.number, True
            break
    return feasible, winner, winner_trial, verified, verifications, steps


def _tune_config(optuna, *, budget, seed, n, verify_n, max_failure_rate, settle_window_s,
                 plant, specs, space, moves_deg, prof) -> dict:
    """The tuning's configuration (its JSON's settings)."""
    return {
        "budget": budget,
        "seed": seed,
        "n": n,
        "verify_n": verify_n,
        "max_failure_rate": max_failure_rate,
        "settle_window_s": settle_window_s,
        "plant": plant,
        "optimizer": f"optuna {optuna.__version__} TPESampler(multivariate, constraints)",
        "specs": specs.to_dict(),
        "search_space": [d.to_dict() for d in space],
        "representative_moves_deg": [list(m) for m in moves_deg],
        "profile": prof.name,
    }


def tune(
    *,
    budget: int = DEFAULT_BUDGET,
    seed: int = 0,
    n: int = DEFAULT_N,
    verify_n: int = DEFAULT_VERIFY_N,
    max_failure_rate: float = DEFAULT_MAX_FAILURE_RATE,
    specs: PhysicalSpecs | None = None,
    profile: Profile | None = None,
    spread: SpreadSpec | None = None,
    space: tuple[Dim, ...] | None = None,
    plant: str = "nonlinear",
    moves_deg=REPRESENTATIVE_MOVES_DEG,
    settle_window_s: float = 10.0,
    workers: int | None = None,
    scheduler=None,
    max_verifications: int = 3,
    progress: Progress | None = None,
) -> TuneResult:
    """Find the loop with the shortest mean time to transmit whose Monte-Carlo failure rate
    stays within ``max_failure_rate``.

    Parameters
    ----------
    budget : candidate evaluations (trials), 1 .. 10 000; the thesis's loop is the first, the
        beyond-PI loop the second.
    seed : the result depends on it (sampler, tuning and verification samples) and on the
        other arguments, never on ``workers`` or ``scheduler``.
    n, verify_n : Monte-Carlo samples per candidate and for the verification.
    max_failure_rate : the constraint, a fraction (0.01 = 1 %).
    specs : the physical specs (default: the profile's ``[specs]``).
    spread : what varies (default: the Monte-Carlo's default spread).
    space : the search space (default :func:`~vsatctl.design.space.search_space` of the
        profile).
    plant : the plant every candidate and the baseline run on ("nonlinear", the sweep's, or
        "flexible"); the effects are the sweep's (every effect, gravity through the linkage,
        correction 1.5).
    workers, scheduler : local threads, or a Dask scheduler address / ``distributed.Client``.
    progress : ``progress(stage, done, total)`` with stage "tune" or "verify".
    """
    _check_tune_args(budget, seed, n, verify_n, max_verifications, max_failure_rate,
                     settle_window_s, plant)  # fmt: skip
    prof, specs, resolved = judging_setup(profile, specs, spread)
    space = search_space(prof) if space is None else space
    tune_seed, verify_seed = 2 * seed, 2 * seed + 1  # two disjoint sample streams
    optuna = _optuna()
    records: list[Trial] = []
    with chunk_mapper(workers, scheduler) as mapper:
        judge = Judge(prof, specs, resolved, mapper, settle_window_s, workers)

        def objective(trial) -> float:
            params = _suggest(trial, space)
            loop = loop_from_params(params, space=space, plant=plant, profile=prof)
            obj = judge.moves(loop, moves_deg).objective_s
            s = judge.sample(loop, n, tune_seed)
            trial.set_user_attr("constraint", s.rate - max_failure_rate)
            records.append(Trial(trial.number, params, loop, obj, s.rate, s.by_spec()))
            if progress is not None:
                progress("tune", len(records), budget)
            return obj

        def verify(loop: ResolvedLoop) -> Verified:
            m = judge.moves(loop, moves_deg)
            return Verified(loop, m, judge.sample(loop, verify_n, verify_seed))

        _search(optuna, objective, seed=seed, budget=budget, prof=prof, space=space)
        feasible, winner, winner_trial, verified, verifications, steps = _verify(
            records,
            verify,
            max_failure_rate=max_failure_rate,
            max_verifications=max_verifications,
            progress=progress,
        )
        baseline = verify(loop_from_params(BASELINE_PARAMS, plant=plant, profile=prof))
        if progress is not None:
            progress("verify", steps, steps)
    config = _tune_config(
        optuna, budget=budget, seed=seed, n=n, verify_n=verify_n,
        max_failure_rate=max_failure_rate, settle_window_s=settle_window_s, plant=plant,
        specs=specs, space=space, moves_deg=moves_deg, prof=prof,
    )  # fmt: skip
    return TuneResult(
        winner=winner,
        winner_trial=winner_trial,
        feasible=bool(feasible),
        verified=verified,
        baseline=baseline,
        trials=tuple(records),
        verifications=tuple(verifications),
        config=config,
    )


# --- the winning loop in a profile copy ------------------------------------------------------
def loop_table(loop: ResolvedLoop) -> dict:
    """The loop as the profile's flat ``[loop]`` table (:class:`vsatctl.profile.Loop`:
    ``controller`` is the kind, then the ControllerSpec, TrajectorySpec and HardwareEffects
    field names; ``trajectory`` the shape or "none"; the S-curve's ``jerk_bits_s3`` and
    ``vmax_down_bits_s``; ``shaper``, ``shaper_freq_hz``, ``shaper_zeta`` for a shaper; None
    values are left out)."""
    c = loop.controller.to_dict()
    out: dict = {"controller": c.pop("kind")}
    out.update(c)
    if loop.trajectory is None:
        out["trajectory"] = "none"
    else:
        t = loop.trajectory.to_dict()
        out["trajectory"] = t.pop("shape", "trapezoid")  # the ResolvedLoop names the shape here
        out.update(t)
    if loop.shaper is not None:
        sh = loop.shaper
        out.update(shaper=sh.kind, shaper_freq_hz=sh.freq_hz, shaper_zeta=sh.zeta)
    out["plant"] = loop.plant
    # the effects that are [loop] keys (a run's noise seed is the scenario's, not the loop's)
    out.update({k: v for k, v in loop.effects.to_dict().items() if k in Loop.model_fields})
    return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items() if v is not None}


def loop_from_table(table: dict, profile: Profile | None = None) -> ResolvedLoop:
    """The inverse of :func:`loop_table`, validated as the profile's ``[loop]`` (unknown
    fields are errors, named) and resolved on ``profile`` (default: the built-in)."""
    from pydantic import ValidationError

    from ..profile import Loop as LoopSection

    try:
        section = LoopSection(**table)
    except ValidationError as err:
        e = err.errors()[0]
        where = ".".join(str(p) for p in e["loc"])
        what = "unknown key" if e["type"] == "extra_forbidden" else e["msg"]
        raise ConfigError(f"[loop].{where}: {what}") from None
    return loop_from_section(section, profile or load_profile(), base="tune")


def profile_has_loop() -> bool:
    """Whether the profile model has a ``[loop]`` section (then a written copy is validated
    as a profile; until then its ``[loop]`` is only read by :func:`loop_from_table`)."""
    return "loop" in Profile.model_fields


def write_profile(result: TuneResult, path: str | Path, source: str | Path | None = None) -> Path:
    """Write a copy of the profile (``source``, default the built-in one) with the winning
    loop as its ``[loop]`` table, comments kept (:func:`write_loop_profile`)."""
    w = result.winner
    return write_loop_profile(
        w.loop,
        path,
        source,
        comment=(
            f"written by vsatctl tune (seed {result.config['seed']}, budget "
            f"{result.config['budget']}): mean time to transmit {w.moves.objective_s:.3f} s, "
            f"failure rate {100 * w.sample.rate:.2f} % of {w.sample.n}"
        ),
    )


def write_loop_profile(
    loop: ResolvedLoop, path: str | Path, source: str | Path | None = None, *, comment: str = ""
) -> Path:
    """Write a copy of the profile (``source``, default the built-in one) with ``loop`` as its
    ``[loop]`` table (:func:`loop_table`), comments kept (tomlkit).  When the profile model has
    a ``[loop]`` section the copy is validated as a profile before it is written."""
    import tomlkit

    from ..profile import builtin_profile_text, profile_from_toml
    from ..profile_rules import required_keys

    text = builtin_profile_text() if source is None else Path(source).read_text("utf-8")
    doc = tomlkit.parse(text)
    tbl = tomlkit.table()
    if comment:
        tbl.comment(comment)
    data = loop_table(loop)
    for key, value in data.items():
        if isinstance(value, dict):
            sub = tomlkit.table()
            for k, v in value.items():
                sub.add(k, v)
            tbl.add(key, sub)
        else:
            tbl.add(key, value)
    # a profile file states every [loop] key the built-in one does (issue 30): the metrics'
    # band is kept from the source, a key the loop leaves at its default is written so
    old = doc["loop"] if "loop" in doc else {}
    for key in required_keys().get("loop", ()):
        if key not in data:
            tbl.add(key, old[key] if key == "band_deg" and key in old
                    else Loop.model_fields[key].default)  # fmt: skip
    if "loop" in doc:
        doc["loop"] = tbl
    else:
        doc.add(tomlkit.nl())
        doc.add("loop", tbl)
    out = Path(path)
    text = tomlkit.dumps(doc)
    if profile_has_loop():
        profile_from_toml(text, source=str(out))
    try:
        write_text_atomic(out, text)
    except OSError as err:
        raise ConfigError(f"--write-profile {out}: cannot write ({err.strerror})") from None
    return out


__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_MAX_FAILURE_RATE",
    "DEFAULT_N",
    "DEFAULT_VERIFY_N",
    "TuneResult",
    "chunk_mapper",
    "loop_from_table",
    "loop_table",
    "profile_has_loop",
    "seeds",
    "tune",
    "wilson_ci95",
    "write_loop_profile",
    "write_profile",
]
