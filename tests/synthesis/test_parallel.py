import operator

import pytest

from synthesis.parallel import run_tasks
from synthesis.streams import Streams
import numpy as np


@pytest.mark.parametrize("jobs", [1, 2])
def test_run_tasks_keeps_task_order(jobs):
    tasks = [(i, 10) for i in range(7)]
    assert run_tasks(operator.mul, tasks, jobs=jobs) == [i * 10 for i in range(7)]


def test_streams_refuse_mismatched_lengths():
    z = np.zeros
    with pytest.raises(ValueError, match="utt1"):
        Streams("utt1", z((10, 6)), z((9, 3)), z((10, 6)), z((10, 68)), z((10, 68), bool))
