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


def _sleep_job(folder: str) -> int:
    """A job that notes its worker's process id, then sleeps long past the test."""
    import os

    (Path(folder) / f"{os.getpid()}.pid").write_text(str(os.getpid()))
    time.sleep(120)
    return os.getpid()


_DRIVER = """
import sys
from sb3_mac.experiments.executor import LocalPool
from tests.test_executor import _sleep_job

if __name__ == "__main__":
    for item, output in LocalPool(2, initializer=None).map(_sleep_job, [sys.argv[1]] * 4):
        print(item, output, flush=True)
"""


def _alive(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
@pytest.mark.integration
def test_a_driver_killed_with_sigkill_takes_its_workers_with_it(tmp_path):
    """kill -9 runs no clean-up in the driver: its workers once kept running (reproduce_paper.py's too)."""
    import os
    import signal
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    driver = subprocess.Popen([sys.executable, "-c", _DRIVER, str(tmp_path)], cwd=root)
    try:
        deadline = time.monotonic() + 120  # each spawned worker imports the package first
        while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = sorted(int(p.read_text()) for p in tmp_path.glob("*.pid"))
        assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    finally:
        driver.send_signal(signal.SIGKILL)
        driver.wait()
    deadline = time.monotonic() + 5
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:  # do not leave them to the rest of the suite
        os.kill(pid, signal.SIGKILL)
    assert left == [], f"workers {left} outlived their killed driver"


def test_die_with_parent_ends_a_worker_whose_parent_is_already_gone():
    """The portable guard: a worker started for a parent that is not its parent (gone, re-parented) exits."""
    import subprocess
    import sys

    code = (
        "import os\n"
        "from sb3_mac.experiments.executor import die_with_parent\n"
        "print('imported', flush=True)\n"
        "die_with_parent(os.getppid() + 10**7)\n"
        "print('survived')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and done.stdout.split() == ["imported"], done.stderr
