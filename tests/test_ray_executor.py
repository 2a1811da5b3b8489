"""The Ray executor (``--executor ray``): the runner's jobs as Ray tasks on a local instance, with the local pool's
results, one writer (the driver), retried tasks recorded once, a driver that resumes and takes its instance with it,
and Optuna workers as Ray tasks on one study. (``compare --quick --executor ray`` against the local pool:
``tests/test_compare_tune.py``.)"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from sb3_mac.experiments import ray_local
from sb3_mac.experiments.code_key import LIBRARIES
from sb3_mac.experiments.executor import Executor, LocalPool
from sb3_mac.experiments.executor_options import executor_from_args
from sb3_mac.experiments.ray_executor import RayExecutor
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import RESULT_FILE, RunSpec, run_all, scratch_root
from tests.test_experiments import tiny as tiny_run

ROOT = Path(__file__).resolve().parents[1]
#: Every test here shares one local instance per test process (it takes seconds to start).
pytestmark = [pytest.mark.xdist_group("ray"), pytest.mark.slow]


@pytest.fixture(scope="module")
def ray_pool():
    executor = RayExecutor(2)
    executor.connect()
    yield executor
    executor.shutdown()


def tiny(**changes) -> RunSpec:
    """The runner tests' small FosterAC run (``tests.test_experiments.tiny``), 3,000 env steps unless changed."""
    return tiny_run(**{"n_timesteps": 3000, **changes})


def test_ray_yields_every_output_and_a_jobs_own_exception_taking_items_lazily(ray_pool):
    import math

    taken = []

    def items():
        for item in (0, 1, 2, -3, 4, 5):
            taken.append(item)
            yield item

    outputs = {}  # a job is an importable function (the workers import it from the shipped code): math.factorial
    for item, output in ray_pool.map(math.factorial, items()):
        assert len(taken) <= len(outputs) + 3  # never more than its 2 CPUs' worth out at once, and one waiting
        outputs[item] = output
    assert {k: v for k, v in outputs.items() if k != -3} == {0: 1, 1: 1, 2: 2, 4: 24, 5: 120}
    assert isinstance(outputs[-3], ValueError) and "negative" in str(outputs[-3])
    assert isinstance(ray_pool, Executor)


def test_runs_on_ray_equal_the_local_pools_bit_for_bit_and_only_the_driver_writes(ray_pool, tmp_path):
    specs = [tiny(seed=0), tiny(seed=1), tiny(env_id="NavigationGrid-v0", env_kwargs={"grid": [5, 5]}, seed=2)]
    local = run_all(specs, tmp_path / "local", workers=0, progress=False)
    on_ray = run_all(specs, tmp_path / "ray", workers=ray_pool, progress=False, record=RunRecord(tmp_path / "r.jsonl"))
    assert not local.failures and not on_ray.failures and on_ray.executed == 3
    for a, b in zip(local.results, on_ray.results):
        assert (a.steps_to_solve, a.timesteps, a.error, a.success_rate) == (
            b.steps_to_solve,
            b.timesteps,
            b.error,
            b.success_rate,
        )
        assert b.code_key == b.spec.code_key and b.code_version == a.code_version  # the driver's code, checked
        assert b.host and set(b.libraries) == set(LIBRARIES)
        folder = tmp_path / "ray" / b.spec.key
        assert (folder / RESULT_FILE).is_file() and (folder / b.model_path).is_file()
        assert "Traceback" not in (folder / "train.log").read_text()
    assert not list(scratch_root().glob(f"*-{specs[0].key}-*"))  # the workers' scratch folders are gone
    lines = (tmp_path / "r.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["key"] for line in lines) == sorted(s.spec_key for s in specs)


def test_a_result_made_by_other_code_is_refused(ray_pool, tmp_path, monkeypatch):
    """The driver refuses a worker's result whose code key is not its own (a node with other code)."""
    from sb3_mac.experiments import runner

    real = runner.check_code

    def pretend_other_code(trained):
        other = dataclasses.replace(trained.result, code_key="0" * 64, host="elsewhere")
        return real(dataclasses.replace(trained, result=other))

    monkeypatch.setattr(runner, "check_code", pretend_other_code)
    spec = tiny(seed=5)
    outcome = run_all([spec], tmp_path, workers=ray_pool, progress=False)
    assert not outcome.results and "trained on elsewhere by other code" in outcome.failures[0].message
    assert not (tmp_path / spec.key / RESULT_FILE).exists()


def test_a_worker_killed_mid_run_is_retried_and_the_record_has_the_run_once(ray_pool, tmp_path):
    spec = tiny(env_id="NavigationGrid-v0", env_kwargs={"grid": [9, 7]}, n_timesteps=30_000, seed=7)
    spec = dataclasses.replace(spec, stop_when_solved=False)
    killed: list[Path] = []

    def kill_first_attempt() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            for folder in scratch_root().glob(f"*-{spec.key}-*"):
                if (folder / "spec.json").exists():  # the attempt has begun: its worker is named in its folder
                    pid = int(folder.name[len(socket.gethostname()) + 1 :].split("-")[0])
                    os.kill(pid, signal.SIGKILL)
                    killed.append(folder)
                    return
            time.sleep(0.02)

    watcher = threading.Thread(target=kill_first_attempt, daemon=True)
    watcher.start()
    record = RunRecord(tmp_path / "record.jsonl")
    outcome = run_all([spec], tmp_path / "runs", workers=ray_pool, progress=False, record=record)
    watcher.join(5)
    assert killed, "the attempt was never seen"
    assert not outcome.failures and outcome.executed == 1 and outcome.results[0].num_timesteps == 30_000
    assert not killed[0].exists()  # the killed attempt's scratch folder was cleaned up by the retry
    keys = [json.loads(line)["key"] for line in (tmp_path / "record.jsonl").read_text().splitlines()]
    assert keys == [spec.spec_key]


_DRIVER = """
import sys
from pathlib import Path
from sb3_mac.experiments.ray_executor import RayExecutor
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import run_all
from tests.test_ray_executor import driver_specs

if __name__ == "__main__":
    folder = Path(sys.argv[1])
    outcome = run_all(driver_specs(), folder / "runs", workers=RayExecutor(2), progress=False,
                      record=RunRecord(folder / "record.jsonl"))
    print("REUSED", outcome.reused, flush=True)
    for result in outcome.results:
        print("ROW", result.spec.name, result.steps_to_solve, result.final_error, flush=True)
"""


def driver_specs() -> list[RunSpec]:
    """The driver's runs: five small trainings, slow enough to stop the driver between them."""
    return [tiny(env_id="NavigationGrid-v0", env_kwargs={"grid": [9, 7]}, n_timesteps=5000, seed=s) for s in range(5)]


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # as a terminal gives it (a background shell ignores it)


def _instance_of(driver: int) -> set[int]:
    """The processes of the local Ray instance that ``driver`` started: its keeper's session."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                command = (entry / "cmdline").read_bytes().split(b"\0")
                session = os.getsid(int(entry.name))
            except OSError:
                continue
            if any(part.endswith(b"ray_local.py") for part in command) and str(driver).encode() in command:
                found.update(ray_local.session_members(session))
    return found


def _finished(folder: Path) -> int:
    return len(list((folder / "runs").glob(f"*/{RESULT_FILE}")))


def _start_and_stop(folder: Path, how: signal.Signals, at_least: int) -> tuple[subprocess.Popen, set[int], str]:
    """Start the driver, wait for ``at_least`` more finished runs and a live instance, then send it ``how``;
    return it once it has ended, its instance's processes while it ran and its error output."""
    before = _finished(folder)
    command = [sys.executable, "-c", _DRIVER, str(folder)]
    driver = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint
    )
    deadline = time.monotonic() + 240
    while _finished(folder) < before + at_least:
        assert driver.poll() is None and time.monotonic() < deadline, driver.communicate()[1][-3000:]
        time.sleep(0.05)
    instance = _instance_of(driver.pid)
    driver.send_signal(how)
    try:
        _, errors = driver.communicate(timeout=60)
    finally:
        if driver.poll() is None:
            driver.kill()
    return driver, instance, errors


def test_a_driver_stopped_by_ctrl_c_or_killed_takes_its_instance_with_it_and_resumes_from_the_record(tmp_path):
    """Ctrl-C cancels the driver's tasks and stops its instance; ``kill -9`` takes the instance with it too; started
    again, the driver reuses every finished run and its tables equal an uninterrupted run's, each run once."""
    interrupted, instance, errors = _start_and_stop(tmp_path, signal.SIGINT, at_least=1)
    assert interrupted.returncode != 0 and "KeyboardInterrupt" in errors and instance
    time.sleep(1.5)  # the keeper looks every 0.5 s
    assert not _alive(instance), "a Ray process of the interrupted driver's instance is left"
    assert _finished(tmp_path) < len(driver_specs())

    killed, instance, _ = _start_and_stop(tmp_path, signal.SIGKILL, at_least=1)
    assert killed.returncode == -signal.SIGKILL and instance
    time.sleep(1.5)
    assert not _alive(instance), "a Ray process of the killed driver's instance is left"
    finished = _finished(tmp_path)
    assert 2 <= finished < len(driver_specs()), "the driver finished before it could be killed"

    again = subprocess.run([sys.executable, "-c", _DRIVER, str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr[-3000:]
    reused = int(next(line.split()[1] for line in again.stdout.splitlines() if line.startswith("REUSED")))
    assert reused >= finished
    rows = [line.split()[1:] for line in again.stdout.splitlines() if line.startswith("ROW")]
    uninterrupted = run_all(driver_specs(), tmp_path / "plain", workers=0, progress=False)
    assert rows == [[r.spec.name, str(r.steps_to_solve), str(r.final_error)] for r in uninterrupted.results]
    keys = [json.loads(line)["key"] for line in (tmp_path / "record.jsonl").read_text().splitlines()]
    assert sorted(set(keys)) == sorted(keys) == sorted(s.spec_key for s in driver_specs())  # each run once


def _alive(pids: set[int]) -> set[int]:
    """Those of ``pids`` that are still running (not zombies)."""
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def test_two_optuna_workers_as_ray_tasks_on_one_sqlite_study_run_exactly_the_trials_asked(ray_pool, tmp_path):
    import optuna

    from sb3_mac.experiments.learners import LEARNERS
    from sb3_mac.experiments.tuning_studies import FINISHED, TuningSettings, chunk_jobs, tune

    storage = tmp_path / "study.db"
    settings = TuningSettings(
        f"sqlite:///{storage}", storage, tmp_path, n_trials=4, n_timesteps=2000, chunk=2, n_startup_trials=1
    )
    task = ("a2c", "CameraGrid-v0:5x5")
    assert [job[2] for job in chunk_jobs([task], settings, 2)] == [0]  # a new study: one job runs its defaults alone
    tune([task], settings, ray_pool)
    study = optuna.load_study(study_name=LEARNERS["a2c"].study_name("CameraGrid-v0", (5, 5)), storage=settings.storage)
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 4 and all(t.state in FINISHED for t in trials)  # the defaults, then 2 workers 2 each
    assert sorted(t.number for t in trials) == list(range(4))  # none lost, none twice
    assert [job[2] for job in chunk_jobs([task], dataclasses.replace(settings, n_trials=8), 2)] == [2, 2]
    log = (tmp_path / f"{study.study_name}.log").read_text()
    assert log.count("running the defaults") == 1


def test_without_ray_the_error_names_the_extra_and_bad_options_are_refused():
    code = (
        "import sys, argparse\n"
        "sys.modules['ray'] = None\n"
        "from sb3_mac.experiments.executor_options import executor_from_args\n"
        "try:\n"
        "    executor_from_args(argparse.Namespace(workers=2, executor='ray', address=None))\n"
        "except ModuleNotFoundError as error:\n"
        "    print(error)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert "the 'cluster' extra: pip install -e '.[cluster]'" in out.stdout, out.stderr
    with pytest.raises(ValueError, match="--address 'auto' needs --executor ray"):
        executor_from_args(argparse.Namespace(workers=2, executor="local", address="auto"))
    assert executor_from_args(argparse.Namespace(workers=3, executor="local", address=None)) == 3
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        RayExecutor(0)
    with pytest.raises(ValueError, match="a Ray job must be an importable module-level function"):
        list(RayExecutor(1).map(lambda x: x, [1]))
    assert isinstance(LocalPool(0), Executor)


def test_the_local_instance_has_a_token_of_its_own_which_the_driver_holds_only_while_it_is_connected(
    ray_pool, monkeypatch
):
    """Ray 2.61 refuses to start a cluster without an authentication token: each local instance makes a random one,
    in its processes' environment and the driver's while connected; the driver's environment is as it was after."""
    auth = ray_pool._instance.auth
    assert auth["RAY_AUTH_MODE"] == "token" and len(auth["RAY_AUTH_TOKEN"]) == 64
    assert {name: os.environ.get(name) for name in ray_local.AUTH_ENV} == auth
    keeper = ray_pool._instance.keeper
    environments = []
    for pid in ray_local.session_members(keeper.pid):
        if pid != keeper.pid:
            with contextlib.suppress(OSError):  # a process of the instance that ended meanwhile
                environments.append(Path(f"/proc/{pid}/environ").read_bytes())
    assert any(f"RAY_AUTH_TOKEN={auth['RAY_AUTH_TOKEN']}".encode() in env for env in environments)

    monkeypatch.setenv("RAY_AUTH_TOKEN", "the user's own")
    monkeypatch.delenv("RAY_AUTH_MODE", raising=False)
    other = ray_local.LocalInstance("127.0.0.1:1", keeper, {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": "x" * 64})
    with ray_local.auth_environment(other):
        assert os.environ["RAY_AUTH_TOKEN"] == "x" * 64 and os.environ["RAY_AUTH_MODE"] == "token"
    assert os.environ["RAY_AUTH_TOKEN"] == "the user's own" and "RAY_AUTH_MODE" not in os.environ
