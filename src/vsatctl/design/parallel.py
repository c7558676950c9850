"""Where the Monte-Carlo chunks of :mod:`vsatctl.design` run: local threads or a Dask cluster
(as ``vsatctl montecarlo --scheduler``).  The workers need vsatctl installed, in the client's
version."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from ..errors import ConfigError
from ..sim.montecarlo.distributed import dask_client
from ..sim.run.batch import default_workers, warm_up


@contextmanager
def chunk_mapper(workers: int | None = None, scheduler=None) -> Iterator[Callable]:
    """``mapper(fn, tasks) -> [fn(t) for t in tasks]`` on local threads or a Dask cluster."""
    if scheduler is not None:
        client, own = dask_client(scheduler)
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
