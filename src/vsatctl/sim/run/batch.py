"""Batch simulation: many closed-loop moves at once, on the one compiled step.

:func:`simulate_batch` takes a list of :class:`~vsatctl.sim.run.scenario.Scenario` (and optionally
per-scenario plant parameters, e.g. the thesis's inconclusive Mm, Ra, friction) and returns the
step metrics of every one (and, on request, the time series).  The scenarios are packed into
rows (:mod:`.table`) and :func:`run_table` runs them, chunk by chunk, on ``workers`` threads
through :func:`vsatctl.sim.kernel.step.run_rows` - the same step ``Simulator.run`` and the daemon
use, so the results are the single-scenario results exactly.  Every feature of a scenario,
the external force series included, is a column or an input of the row: there is no other
path.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError, is_number
from ...kinematics import ElevationLinkage
from ...profile import Profile
from ..kernel import step as K
from ..kernel.schema import METRIC_NAMES, NM, NSIG, SIGNAL_NAMES, P
from ..kernel.table import (
    PARAM_FIELDS,
    BatchTable,
    context_for,
    nominal_params,
    pack_columns,
    pack_scenarios,
    profile_with,
)
from .result import DEFAULT_BAND_DEG, SimResult, StepMetrics, check_metric_options
from .scenario import Scenario

DEFAULT_CHUNK = 1024


def default_workers() -> int:
    """Threads for the batch: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


_warm_lock = threading.Lock()
_warm = {"done": False, "seconds": 0.0}


def warm_up() -> float:
    """Compile (or load from numba's cache) the kernel; returns the seconds it took (0 when
    already done in this process)."""
    with _warm_lock:
        if _warm["done"]:
            return 0.0
        t0 = time.perf_counter()
        t = pack_columns(Scenario(1000, 1010, duration_s=0.02), 1, check=False)
        out = np.empty((1, NM))
        K.run_rows(t.F, t.S, t.fext, out, np.zeros((1, NSIG, 1)), 1, True, True)
        _warm["done"] = True
        _warm["seconds"] = time.perf_counter() - t0
        return _warm["seconds"]


def set_metric_options(
    table: BatchTable,
    band_pct: float = 2.0,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    residual_window_s: float = 2.0,
    band_deg: float = DEFAULT_BAND_DEG,
) -> None:
    """Write the metric settings (validated) into every row of ``table``; ``band_deg`` is
    the absolute settling band, in BITS at each row's target."""
    check_metric_options(band_pct, rise_limits, residual_window_s, band_deg)
    F = table.F
    F[:, P.BAND_PCT] = float(band_pct)
    F[:, P.BAND_ABS_BITS] = float(band_deg) / F[:, P.DEG_PER_BIT]
    F[:, P.RISE_LO], F[:, P.RISE_HI] = (float(v) for v in rise_limits)
    F[:, P.RESIDUAL_WINDOW_S] = float(residual_window_s)


def run_table(
    table: BatchTable,
    *,
    band_pct: float = 2.0,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    residual_window_s: float = 2.0,
    band_deg: float = DEFAULT_BAND_DEG,
    series: bool = False,
    workers: int | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
    shortcut: bool = True,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Run every row from its state to the end of its run; returns the metrics (n x NM,
    columns schema.METRIC_NAMES) and, with ``series``, the signals (n x NSIG x max steps,
    columns schema.SIGNAL_NAMES, NaN after each run's end).  ``shortcut`` False disables the
    exact fixed-point exit (for tests and benchmarks: the results are the same)."""
    warm_up()
    set_metric_options(table, band_pct, rise_limits, residual_window_s, band_deg)
    n = len(table)
    out = np.full((n, NM), np.nan)
    n_max = int(table.n_steps.max()) if n else 0
    ser = np.full((n, NSIG, n_max), np.nan) if series else np.zeros((1, NSIG, 1))
    workers = default_workers() if workers is None else max(1, int(workers))
    chunk_size = max(1, int(chunk_size))
    bounds = [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]
    done = [0]
    lock = threading.Lock()

    def work(ab):
        a, b = ab
        s = ser[a:b] if series else ser
        K.run_rows(table.F[a:b], table.S[a:b], table.fext, out[a:b], s, n_max, series, shortcut)
        if progress is not None:
            with lock:
                done[0] += b - a
                progress(done[0], n)

    if workers == 1 or len(bounds) <= 1:
        for ab in bounds:
            work(ab)
    else:
        with ThreadPoolExecutor(max_workers=min(workers, len(bounds))) as pool:
            list(pool.map(work, bounds))
    return out, (ser if series else None)


@dataclass(frozen=True)
class BatchResult:
    """Step metrics (and optionally time series) of a batch of scenarios.

    ``metrics[name]`` is an array over the scenarios for every :class:`StepMetrics` field;
    ``series[name]`` (with ``series=True``) is (n x steps) for every signal of
    :data:`vsatctl.sim.kernel.schema.SIGNALS`, NaN after a run's last sample.
    """

    metrics: dict[str, np.ndarray]
    n_steps: np.ndarray
    period_s: float
    band_pct: float
    series: dict[str, np.ndarray] | None = None
    elapsed_s: float = 0.0

    def __len__(self) -> int:
        return int(self.n_steps.size)

    def __repr__(self) -> str:
        n = len(self)
        settled = self.metrics.get("settled")
        st = self.metrics.get("settling_time_s")
        text = f"<BatchResult {n} scenario{'' if n == 1 else 's'}, T {self.period_s:g} s"
        if n:
            text += f", up to {int(self.n_steps.max()) * self.period_s:g} s"
        if settled is not None and n:
            text += f": {int(np.count_nonzero(settled == 1.0))} settled (+-{self.band_pct:g} %)"
        if st is not None and n and np.any(np.isfinite(st)):
            text += f", settling time max {np.nanmax(st):.2f} s"
        series = "with series" if self.series is not None else "metrics only"
        return text + f", {series}, {self.elapsed_s:.2f} s elapsed>"

    def step_metrics(self, i: int) -> StepMetrics:
        """The metrics of scenario ``i`` as ``Simulator.run`` reports them."""
        m = {k: float(v[i]) for k, v in self.metrics.items()}
        return StepMetrics.from_kernel(m, self.band_pct, DEFAULT_BAND_DEG)

    def time_s(self, i: int) -> np.ndarray:
        return np.arange(int(self.n_steps[i])) * self.period_s

    def sim_result(
        self, i: int, scenario: Scenario, linkage: ElevationLinkage | None = None
    ) -> SimResult:
        """Scenario ``i`` as a :class:`SimResult` (needs ``series=True``)."""
        if self.series is None:
            raise ConfigError("sim_result needs the batch run with series=True")
        n = int(self.n_steps[i])
        sig = np.stack([self.series[name][i, :n] for name in SIGNAL_NAMES])
        return SimResult.from_signals(
            scenario, sig, self.step_metrics(i), linkage or ElevationLinkage()
        )

    def to_dict(self) -> dict:
        """JSON-ready: the metrics per scenario (NaN: null), the steps and the settings."""
        return {
            "n": len(self),
            "period_s": self.period_s,
            "band_pct": self.band_pct,
            "elapsed_s": self.elapsed_s,
            "n_steps": self.n_steps.tolist(),
            "metrics": {
                k: [None if v != v else v for v in a.tolist()] for k, a in self.metrics.items()
            },  # fmt: skip
        }


def simulate_batch(
    scenarios: Sequence[Scenario],
    profile: Profile | None = None,
    *,
    params: Sequence[Mapping[str, float] | None] | None = None,
    band_pct: float = 2.0,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    residual_window_s: float = 2.0,
    series: bool = False,
    workers: int | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
) -> BatchResult:
    """Simulate many scenarios together; the same results as :meth:`Simulator.run` on each.

    Parameters
    ----------
    scenarios : sequence of Scenario
        The moves (any mix of plants, controllers, trajectories, effects, disturbances,
        external force series); start and target in the operating range.
    profile : Profile, optional
        The antenna profile (default: the built-in SF1200).
    params : sequence of mapping or None, optional
        Per scenario, plant parameters that differ from the profile (:data:`PARAM_FIELDS`,
        e.g. ``{"moving_mass_kg": 12, "coulomb_n": 80}``; None or absent: the scenario's own
        ``plant_params``); the single-run equivalent is
        ``Simulator(profile_with(profile, params[i])).run(scenarios[i])``.
    band_pct : float, optional
        Relative settling band [% of the move] (0..50, exclusive of 0; default 2; never
        narrower than 0.5 BITS).  The absolute band of ``settling_abs_s`` is 0.1 deg
        (``DEFAULT_BAND_DEG``; this function takes no ``band_deg``).
    rise_limits : (float, float), optional
        The rise time's fractions of the move, 0 <= lo < hi <= 1 (default 0.1, 0.9).
    residual_window_s : float, optional
        Final window of the residual oscillation [s] (0..3600; default 2).
    series : bool, optional
        Also return the time series (memory: n x steps x 12 doubles).  Default False.
    workers : int, optional
        Threads (default: the available cores).
    chunk_size : int, optional
        Scenarios per kernel call (bounds the working memory; progress granularity);
        default 1024.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.

    Returns
    -------
    BatchResult
        ``metrics[name]``: an array over the scenarios for every :class:`StepMetrics` field
        (units as there: BITS, deg, s, %, bits); ``n_steps``, the controller period
        ``period_s`` [s] and, with ``series``, ``series[name]`` (n x steps, NaN after a
        run's end).  ``sim_result(i, scenario)`` rebuilds one :class:`SimResult`.

    Raises
    ------
    OutOfRangeError
        A start or target outside the operating range.
    ConfigError
        A metric setting out of its range, an unknown plant parameter, or ``params`` of the
        wrong length.

    Examples
    --------
    >>> from vsatctl.sim import Scenario
    >>> r = simulate_batch([Scenario(1000, 4000), Scenario(4000, 1000)])
    >>> r.metrics["final_bits"].shape
    (2,)
    """
    t0 = time.perf_counter()
    if not is_number(band_pct):
        check_metric_options(band_pct, rise_limits, residual_window_s)
    ctx = context_for(profile)
    table = pack_scenarios(scenarios, profile, params)
    out, ser = run_table(
        table,
        band_pct=band_pct,
        rise_limits=rise_limits,
        residual_window_s=residual_window_s,
        series=series,
        workers=workers,
        chunk_size=chunk_size,
        progress=progress,
    )
    metrics = {name: out[:, j].copy() for j, name in enumerate(METRIC_NAMES)}
    sdict = None
    if ser is not None:
        sdict = {name: ser[:, j, :] for j, name in enumerate(SIGNAL_NAMES)}
    return BatchResult(
        metrics=metrics,
        n_steps=table.n_steps.copy(),
        period_s=ctx.T,
        band_pct=band_pct,
        series=sdict,
        elapsed_s=time.perf_counter() - t0,
    )


__all__ = [
    "PARAM_FIELDS",
    "BatchResult",
    "BatchTable",
    "default_workers",
    "nominal_params",
    "pack_columns",
    "pack_scenarios",
    "profile_with",
    "run_table",
    "set_metric_options",
    "simulate_batch",
    "warm_up",
]
