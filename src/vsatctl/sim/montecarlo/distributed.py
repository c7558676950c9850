"""Monte-Carlo chunks on a Dask distributed cluster (``vsatctl montecarlo --scheduler ADDR``).

The job (a few kB: the loop, the resolved spread, the specs and the profile) is scattered to
the workers once; each chunk is one task that samples, simulates and reduces its own
scenarios on the worker (nothing per scenario travels but the compact results).  Results
stream back as chunks complete.  A chunk whose worker is lost is rescheduled by the Dask
scheduler itself; a chunk whose task ends in an error (including ``KilledWorker``, when a
chunk has already taken several workers down) is resubmitted up to ``retries`` times.  As the
chunk's samples come from the seed and its position, a retried chunk gives the same numbers.

The workers need vsatctl (and numba) installed, in the same version as the client.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Iterable

from ...errors import ConfigError


def dask_client(scheduler):
    """``(client, owned)`` for a scheduler address (or an existing ``distributed.Client``):
    ``owned`` says whether the caller must close it.  A missing Dask or a bad address is a
    :class:`ConfigError` that says what to do."""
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
    except (OSError, TimeoutError, ValueError) as err:  # ValueError: a malformed address
        raise ConfigError(
            f"cannot connect to the Dask scheduler {scheduler!r} (expected tcp://HOST:PORT): {err}"
        ) from None


def run_chunks(
    scheduler,
    job,
    chunks: Iterable[int],
    collect: Callable,
    *,
    retries: int = 2,
) -> int:
    """Run :func:`vsatctl.sim.montecarlo.sweep.run_chunk` for each chunk on the cluster and call
    ``collect(result)`` as each completes (in completion order).  Returns the number of
    resubmissions.  ``scheduler``: an address or a ``distributed.Client``."""
    from .sweep import run_chunk

    client, own = dask_client(scheduler)  # first: it explains a missing Dask
    from distributed import as_completed

    token = uuid.uuid4().hex[:12]
    resubmitted = 0
    try:
        [job_f] = client.scatter([job], broadcast=True, hash=False)
        attempts: dict[int, int] = {}
        chunk_of: dict[str, int] = {}

        def submit(c: int):
            attempts[c] = attempts.get(c, 0) + 1
            fut = client.submit(
                run_chunk,
                job_f,
                c,
                key=f"vsatctl-mc-{token}-{c}-{attempts[c]}",
                retries=1,
                pure=False,
            )
            chunk_of[fut.key] = c
            return fut

        futures = [submit(c) for c in chunks]
        pending = as_completed(futures, with_results=True, raise_errors=False)
        for fut, res in pending:
            c = chunk_of.pop(fut.key)
            if fut.status == "finished":
                fut.release()  # the result is here: the cluster may forget it
                collect(res)
                continue
            if attempts[c] > retries:
                raise ConfigError(
                    f"Monte-Carlo chunk {c} failed {attempts[c]} times on the cluster: "
                    f"{type(res).__name__}: {res}"
                )
            fut.release()
            resubmitted += 1
            pending.add(submit(c))
    finally:
        if own:
            client.close()
    return resubmitted


__all__ = ["run_chunks"]
