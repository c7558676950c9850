"""Where the Monte-Carlo chunks of :mod:`vsatctl.design` run: local threads or a Dask cluster
(as ``vsatctl montecarlo --scheduler``).  The workers need vsatctl installed, in the client's
version."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from ..errors import ConfigError
from ..sim.batch import default_workers, warm_up


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - dask is in the 'distributed' and 'test' extras
        raise ConfigError(
            "--scheduler needs Dask: pip install 'vsatctl[distributed]' (dask[distributed])"
        ) from None
    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ConfigError(f"scheduler must be an address like tcp://host:8786, got {scheduler!r}")
    try:
        return Client(scheduler, timeout="10s"), True
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(
            f"cannot connect to the Dask scheduler {scheduler!r} (expected tcp://HOST:PORT): {err}"
        ) from None


@contextmanager
def chunk_mapper(workers: int | None = None, scheduler=None) -> Iterator[Callable]:
    """``mapper(fn, tasks) -> [fn(t) for t in tasks]`` on local threads or a Dask cluster."""
    if scheduler is not None:
        client, own = _dask_client(scheduler)
        try:

            def dask_map(fn, tasks):
                futures = client.map(fn, tasks, pure=False)
                return client.gather(futures)

            yield dask_map
        finally:
            if own:
                client.close()
        return
    workers = default_workers() if workers is None else workers
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    warm_up()
    if workers == 1:
        yield lambda fn, tasks: [fn(t) for t in tasks]
        return
    with ThreadPoolExecutor(max_workers=workers) as pool:
        yield lambda fn, tasks: list(pool.map(fn, tasks))


__all__ = ["chunk_mapper"]
