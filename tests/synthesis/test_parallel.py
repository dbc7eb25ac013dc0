import numpy as np
import operator

import pytest

from synthesis.parallel import run_tasks
from synthesis.streams import Streams



@pytest.mark.parametrize("jobs", [1, 2])
def test_run_tasks_keeps_task_order(jobs):
    tasks = [(i, 10) for i in range(7)]
    assert run_tasks(operator.mul, tasks, jobs=jobs) == [i * 10 for i in range(7)]


def test_streams_refuse_mismatched_lengths():
    z = np.zeros
    with pytest.raises(ValueError, match="utt1"):
        Streams("utt1", z((10, 6)), z((9, 3)), z((10, 6)), z((10, 68)), z((10, 68), bool))


def seeded_draw(seed, n):
    return np.random.default_rng(seed).normal(size=n).tolist()


def test_dask_cluster_gives_the_same_results_as_the_local_pool():
    from distributed import LocalCluster

    tasks = [(seed, 5) for seed in range(6)]
    local = run_tasks(seeded_draw, tasks, jobs=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = run_tasks(seeded_draw, tasks, dask=cluster.scheduler_address)
    assert remote == local
