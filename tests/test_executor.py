"""The executor: one way to run many jobs, which starts nothing once asked to stop and loses nothing it ran."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from sb3_mac.experiments.executor import Executor, LocalPool, executor_for

#: In this process, and in two spawned workers (slow: each worker imports torch before its first job).
WORKERS = [0, pytest.param(2, marks=pytest.mark.slow)]


def _job(item: tuple[str, int]) -> int:
    folder, index = item
    time.sleep(0.4)
    (Path(folder) / f"ran-{index}").touch()  # the job's side effect: it ran
    if index == 1:
        raise ValueError("job 1 fails")
    return index * 10


@pytest.mark.parametrize("workers", WORKERS)
def test_every_job_is_yielded_with_its_output_or_its_error(tmp_path, workers):
    items = [(str(tmp_path), i) for i in range(4)]
    results = dict(LocalPool(workers).map(_job, items))
    assert {item[1]: out for item, out in results.items() if not isinstance(out, BaseException)} == {
        0: 0,
        2: 20,
        3: 30,
    }
    assert isinstance(results[items[1]], ValueError)


@pytest.mark.parametrize("workers", WORKERS)
def test_once_stopped_nothing_more_starts_and_every_job_that_ran_is_yielded(tmp_path, workers):
    items = [(str(tmp_path), i) for i in range(8)]
    yielded = []
    for item, _ in LocalPool(workers).map(_job, items, should_stop=lambda: len(yielded) >= 1):
        yielded.append(item[1])
    ran = sorted(int(p.name.split("-")[1]) for p in tmp_path.glob("ran-*"))
    assert sorted(yielded) == ran  # nothing that ran is lost
    assert 1 <= len(ran) < len(items)  # and the rest never started


def test_bad_workers_are_refused_and_an_executor_passes_through():
    with pytest.raises(ValueError, match="workers must be an integer >= 0"):
        LocalPool(-1)
    with pytest.raises(ValueError, match="expected a number of workers"):
        executor_for("two")
    pool = LocalPool(0)
    assert executor_for(pool) is pool and isinstance(pool, Executor)
