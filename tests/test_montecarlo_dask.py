"""Monte-Carlo on a Dask cluster (issue 8, deliverable 3): the same result as locally, results
streamed per chunk, a lost worker's chunk retried."""

import json
import os
import signal

import pytest

from vsatctl.errors import ConfigError
from vsatctl.jsonable import to_jsonable as _jsonable
from vsatctl.sim.montecarlo.sweep import run_montecarlo

distributed = pytest.importorskip("distributed")

N, SEED, CHUNK = 1500, 11, 256


def as_json(result) -> str:
    return json.dumps(_jsonable(result.to_dict()), allow_nan=False, sort_keys=True)


@pytest.fixture(scope="module")
def local():
    return run_montecarlo(N, seed=SEED)


def test_local_cluster_gives_the_local_result_streamed_per_chunk(local):
    calls = []
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        r = run_montecarlo(
            N,
            seed=SEED,
            scheduler=client,
            chunk_size=CHUNK,
            progress=lambda d, n: calls.append(d),
        )
    assert as_json(r) == as_json(local)
    assert len(calls) == -(-N // CHUNK) and calls[-1] == N  # one update per chunk


def test_scheduler_address_string(local):
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        dashboard_address=None,
    ) as cluster:
        r = run_montecarlo(N, seed=SEED, scheduler=cluster.scheduler_address, chunk_size=512)
    assert as_json(r) == as_json(local)


def test_bad_scheduler_is_refused():
    with pytest.raises(ConfigError, match="scheduler must be an address"):
        run_montecarlo(10, scheduler=42)


@pytest.mark.slow
def test_a_lost_workers_chunk_is_retried(local):
    # Real worker processes under nannies; one is killed (SIGKILL) as soon as the first chunk
    # is back, while others are in flight: its chunks are recomputed elsewhere.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        pids = [w.process.pid for w in cluster.workers.values()]
        killed = []

        def kill_once(done, n):
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(done)

        r = run_montecarlo(
            N,
            seed=SEED,
            scheduler=cluster.scheduler_address,
            chunk_size=CHUNK,
            progress=kill_once,
        )
        assert killed
    assert as_json(r) == as_json(local)
