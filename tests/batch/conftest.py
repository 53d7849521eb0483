"""One LocalCluster for the batch tests (2 worker processes, one thread each, lavapipe on one thread: the
machine is shared), started once: a cluster costs seconds to start and each worker builds its GPU device."""

import os

import pytest


@pytest.fixture(scope="session")
def cluster(tmp_path_factory):
    distributed = pytest.importorskip("distributed")
    cache = tmp_path_factory.mktemp("batch-cache")  # the workers' bake cache: the test run's own
    env = {"LP_NUM_THREADS": "1", "CHIAROSCURO_CACHE": str(cache), "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp")}
    local = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, env=env, dashboard_address=":0")
    client = distributed.Client(local)
    yield client
    client.close()
    local.close()


def worker_pids(client) -> dict:
    """worker address -> its process id."""
    return client.run(os.getpid)
