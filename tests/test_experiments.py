"""The experiment runner (sb3_mac.experiments): specs, the solve rule, resuming, failures, statistics."""

from __future__ import annotations

import dataclasses
import itertools
import json
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from scipy import stats
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mac.evaluation import ExhaustiveResult, first_solved_check, solved_at
from sb3_mac.experiments import RunResult, RunSpec, run, run_all, runner
from sb3_mac.experiments.runner import RESULT_FILE
from sb3_mac.experiments.statistics import iqm_ci, iqm_ratio_ci, performance_profile, solved_fraction_ci
from tests.fake_results import fake_result


class InterruptAt700(BaseCallback):
    """Ctrl-C in the middle of training (the zoo catches the KeyboardInterrupt and returns normally)."""

    def _on_step(self) -> bool:
        if self.num_timesteps == 700:
            raise KeyboardInterrupt
        return True


def result(error: float, success: float = 1.0) -> ExhaustiveResult:
    return ExhaustiveResult(error=error, success_rate=success, mean_excess_steps=0.0, n_samples=24, wrong_moves=0)


def test_solved_at_is_the_first_solved_check_confirmed_by_the_next_ones():
    history = [(1, result(0.5)), (2, result(0.0)), (3, result(0.2)), (4, result(0.05)), (5, result(0.01))]
    assert solved_at(history) == 2
    assert solved_at(history, confirm_checks=1) == 4  # check 2 was not confirmed at check 3
    assert solved_at(history, confirm_checks=2) is None
    assert solved_at(history, max_error=0.01) == 2
    # Every start must reach the goal, whatever the error.
    assert solved_at([(1, result(0.0, success=0.96))]) is None
    with pytest.raises(ValueError, match="confirm_checks"):
        solved_at(history, confirm_checks=-1)


def test_checks_past_the_budget_neither_solve_nor_confirm():
    """PPO trains to the end of its last rollout (301,056 of 300,000 env steps) and is checked there once more: a
    learner that stops at the budget gets no such check, so it must not confirm a solve first seen at the budget."""
    history = [(295_000, result(5.6, success=0.9)), (300_000, result(0.0)), (301_056, result(0.0))]
    assert solved_at(history, confirm_checks=1) == 300_000
    assert solved_at(history, confirm_checks=1, budget=300_000) is None
    assert solved_at(history, budget=300_000) == 300_000  # unconfirmed, a check at the budget still solves
    assert solved_at(history[:1] + history[2:], budget=300_000) is None  # nor does a first solve past it
    with pytest.raises(ValueError, match="one solved flag per check"):
        first_solved_check([1, 2], [True])


def test_a_kept_result_is_read_by_todays_solve_rule(tmp_path):
    """A run recorded as solved at 300,000, confirmed only past its budget, reads back as unsolved."""
    spec = tiny(n_timesteps=300_000, confirm_checks=1)
    kept = fake_result(spec, 300_000, seconds=5.0)
    kept = dataclasses.replace(
        kept,
        timesteps=(295_000, 300_000, 301_056),
        error=(5.6, 0.0, 0.0),
        success_rate=(0.9, 1.0, 1.0),
        train_wall_clock=(4.0, 5.0, 5.1),
        train_cpu_time=(4.0, 5.0, 5.1),
    )
    read = RunResult.from_dict(json.loads(json.dumps(kept.as_dict())))
    assert (read.steps_to_solve, read.wall_clock_to_solve, read.cpu_time_to_solve) == (None, None, None)
    later = dataclasses.replace(kept, error=(0.0, 0.0, 0.0), success_rate=(1.0, 1.0, 1.0))  # solved at 295,000
    read = RunResult.from_dict(later.as_dict())
    assert (read.steps_to_solve, read.wall_clock_to_solve, read.cpu_time_to_solve) == (295_000, 4.0, 4.0)


def tiny(**changes) -> RunSpec:
    fields = dict(
        algo="foster_ac",
        env_id="CameraGrid-v0",
        seed=0,
        n_timesteps=5000,
        env_kwargs={"grid": [5, 5]},
        config="defaults",
        eval_freq=500,
    )
    return RunSpec(**{**fields, **changes})


def test_spec_is_hashable_serialisable_and_keyed_by_its_content(tmp_path):
    spec = tiny(hyperparams={"gamma": 0.7})
    assert spec.grid == (5, 5) and hash(spec) == hash(tiny(hyperparams={"gamma": 0.7}))
    assert RunSpec.from_dict(json.loads(json.dumps(spec.as_dict()))) == spec
    assert spec.key == tiny(hyperparams={"gamma": 0.7}).key
    assert spec.key.startswith("foster_ac_CameraGrid-v0_5x5_seed0-")
    assert len({spec.key, tiny(seed=1).key, tiny(hyperparams={"gamma": 0.9}).key, tiny(confirm_checks=1).key}) == 4
    # The key follows the config file's content, so a retuned config is not mistaken for the old one.
    config = tmp_path / "foster_ac.yml"
    config.write_text("CameraGrid-v0:\n  policy: PlaceCellPolicy\n  gamma: 0.7\n")
    before = tiny(config=str(config)).key
    config.write_text("CameraGrid-v0:\n  policy: PlaceCellPolicy\n  gamma: 0.9\n")
    assert tiny(config=str(config)).key != before


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"vec_env": "subproc"}, "vec_env"),
        ({"n_timesteps": 0}, "n_timesteps"),
        ({"config": "tuned"}, "config"),
        ({"seed": 1.5}, "seed"),
        ({"hyperparams": {"policy_kwargs": {"net_arch": [8]}}}, "hyperparams"),
    ],
)
def test_bad_specs_are_refused_by_name(changes, message):
    with pytest.raises(ValueError, match=message):
        tiny(**changes)


@pytest.mark.slow
def test_runner_runs_resumes_and_keeps_results_when_a_run_fails(tmp_path):
    """A tiny job end to end: a run that solves and stops once confirmed, a run that fails, then a re-invocation."""
    from sb3_mac.foster_ac import FosterAC

    good = tiny(stop_when_solved=True, confirm_checks=1)
    bad = tiny(seed=1, hyperparams={"learning_rate": "not-a-schedule"})
    stale = tmp_path / good.key / "zoo" / "left-over-by-a-killed-run"
    stale.mkdir(parents=True)

    first = run_all([good, bad], tmp_path, workers=1, progress=False)
    assert (first.reused, first.executed) == (0, 1)
    assert [f.spec for f in first.failures] == [bad] and "ValueError" in first.failures[0].message
    assert not (tmp_path / bad.key / RESULT_FILE).exists() and "Traceback" in first.failures[0].log.read_text()
    (done,) = first.results
    assert not stale.exists()  # an unfinished folder is started afresh
    # Solved at a check, confirmed at the next one, and stopped there: far below the budget.
    assert done.steps_to_solve is not None and done.steps_to_solve % good.eval_freq == 0
    assert done.num_timesteps == done.steps_to_solve + good.eval_freq < good.n_timesteps
    assert all(e <= 0.05 for e in done.error[-2:]) and done.final_success_rate == 1.0
    assert 0 < done.wall_clock_to_solve <= done.train_time <= done.wall_clock
    # CPU time is kept at every check beside the wall clock; training runs on one thread, so it cannot be far more.
    assert len(done.train_cpu_time) == len(done.timesteps) and list(done.train_cpu_time) == sorted(done.train_cpu_time)
    assert 0 < done.cpu_time_to_solve <= done.train_cpu <= 1.5 * done.train_time + 0.5
    assert done.timesteps == tuple(range(good.eval_freq, done.num_timesteps + 1, good.eval_freq))
    model = FosterAC.load(tmp_path / good.key / done.model_path)
    assert model.num_timesteps == done.num_timesteps

    stored = (tmp_path / good.key / RESULT_FILE).read_bytes()
    second = run_all([good, bad], tmp_path, workers=0, progress=False)
    assert (second.reused, second.executed, len(second.failures)) == (1, 0, 1)
    assert second.results[0].reused and second.results[0].as_dict() == done.as_dict()
    assert (tmp_path / good.key / RESULT_FILE).read_bytes() == stored  # the failed re-run touched nothing else


def test_statistics_are_rliables_iqm_with_bootstrap_cis():
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 100.0])
    estimates = iqm_ci({"a": values, "same": [3.0, 3.0, 3.0]})
    a = estimates["a"]
    assert a.value == pytest.approx(stats.trim_mean(values, 0.25)) == pytest.approx(4.5)
    assert a.low <= a.value <= a.high and a.low >= 1.0
    assert estimates["same"] == (3.0, 3.0, 3.0)
    assert iqm_ratio_ci(2 * values, values).value == pytest.approx(2.0)
    profile, ci = performance_profile({"a": [100, 200, None, 400]}, [0, 100, 250, 1000])["a"]
    np.testing.assert_allclose(profile, [0.0, 0.25, 0.5, 0.75])  # the unsolved run never counts, but stays counted
    assert np.all(ci[0] <= profile) and np.all(profile <= ci[1])
    fraction = solved_fraction_ci(10, 10)
    assert fraction.value == 1.0 and fraction.high == 1.0 and 0.65 < fraction.low < 0.75
    with pytest.raises(ValueError, match="finite"):
        iqm_ci({"a": [1.0, np.inf]})


def test_bootstrap_cis_repeat_and_leave_numpys_global_generator_alone():
    """rliable resamples from numpy's global generator: a regenerated document must repeat its CIs anyway."""
    groups = {"a": [2.5, 3.1, 2.2, 3.4, 2.6], "b": [19, 20, 21, 39, 18, 19, 21, 23, 18, 21]}
    np.random.seed(123)  # noqa: NPY002
    first = iqm_ci(groups)
    after = np.random.random()  # noqa: NPY002
    np.random.seed(7)  # noqa: NPY002
    assert iqm_ci(groups) == first
    # A group's CI is its own: the same whichever other groups share the call (a table's other rows).
    assert iqm_ci({"b": groups["b"]})["b"] == first["b"] == iqm_ci({"x": [1.0, 7.0, 3.0], **groups})["b"]
    spread = {"c": np.random.default_rng(0).normal(size=20)}  # continuous values: another seed moves the CI
    assert iqm_ci(spread, seed=1) != iqm_ci(spread, seed=0) == iqm_ci(spread, seed=0)
    np.random.seed(123)  # noqa: NPY002
    performance_profile({"a": [100, 200, None, 400]}, [0, 100, 250, 1000])
    assert np.random.random() == after  # noqa: NPY002  (the caller's draws are those it would have had)


def test_an_interrupted_run_is_not_recorded_as_finished(tmp_path):
    spec = tiny(n_timesteps=2000, hyperparams={"callback": f"{__name__}.InterruptAt700"})
    outcome = run_all([spec], tmp_path, workers=0, progress=False)
    assert not outcome.results and "700 of 2000" in outcome.failures[0].message
    assert not (tmp_path / spec.key / RESULT_FILE).exists()


_HOLD = (
    "import fcntl, sys, time\n"
    "file = open(sys.argv[1], 'a+')\n"
    "fcntl.flock(file.fileno(), fcntl.LOCK_EX)\n"
    "print('held', flush=True)\n"
    "time.sleep(float(sys.argv[2]))\n"
    "print(time.time(), flush=True)\n"  # the moment before it lets go: the OS frees the lock only at exit
)


def _holder(lock, seconds: float) -> tuple[subprocess.Popen, dict]:
    """Another live process that holds ``lock`` (with the OS, as a run does) until it ends after ``seconds``;
    ``ended["at"]`` is the time it printed just before it let go (the reaper thread's own clock can run late
    under load, after the waiting run has already taken the lock)."""
    command = [sys.executable, "-c", _HOLD, str(lock), str(seconds)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "held"
    ended: dict = {}

    def reap() -> None:
        last = process.stdout.readline().strip()  # printed before the lock is let go, so read before it is
        if last:
            ended["at"] = float(last)
        process.wait()

    threading.Thread(target=reap, daemon=True).start()
    return process, ended


def test_a_run_waits_for_the_live_process_that_holds_it_and_takes_over_a_dead_ones_lock(tmp_path, capsys):
    """Two invocations sharing a results folder never train one run at once; a killed run's lock is no obstacle."""
    spec = tiny(n_timesteps=1000)
    lock = tmp_path / f"{spec.key}.lock"
    _, ended = _holder(lock, 1.0)
    done = run(spec, tmp_path)
    started = (tmp_path / spec.key / "spec.json").stat().st_mtime
    assert "at" in ended and started >= ended["at"] - 0.05  # it began only once the holder was gone
    assert done.num_timesteps == 1000 and not lock.exists()
    waits = [line for line in capsys.readouterr().err.splitlines() if "waiting for another process" in line]
    assert waits == [f"waiting for another process's run of {spec.key}: it holds the lock {lock}"]  # once

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    other = tiny(n_timesteps=1000, seed=1)
    (tmp_path / f"{other.key}.lock").write_text(dead.stdout.strip())  # left by a process that is gone
    assert run(other, tmp_path).num_timesteps == 1000 and not (tmp_path / f"{other.key}.lock").exists()


def test_a_stale_lock_file_naming_a_live_unrelated_process_does_not_block(tmp_path, capsys):
    """A lock file left by a killed run whose process id is now another live process's (pids are reused):
    it once blocked drive forever, with no output. The OS holds nobody's lock on it: the run goes ahead."""
    import os

    spec = tiny(n_timesteps=1000)
    lock = tmp_path / f"{spec.key}.lock"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        for pid in (sleeper.pid, os.getpid(), os.getppid()):  # live, and none holds the lock
            lock.write_text(f"{pid}\n")
            outcome: dict = {}

            def take(outcome=outcome) -> None:
                with runner._run_lock(lock):
                    outcome["done"] = True

            worker = threading.Thread(target=take, daemon=True)
            worker.start()
            worker.join(10)
            assert "done" in outcome, f"a stale lock naming live process {pid} blocked"
        done = run(dataclasses.replace(spec, seed=3), tmp_path)
        assert done.num_timesteps == 1000
    finally:
        sleeper.kill()
        sleeper.wait()
    assert "waiting" not in capsys.readouterr().err


@pytest.mark.slow
def test_two_processes_never_hold_one_run_lock_at_once(tmp_path):
    """Four processes take one lock in turn, each noting when it holds it: no two holds overlap."""
    lock, log = tmp_path / "k.lock", tmp_path / "holds.txt"
    code = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "from sb3_mac.experiments import runner\n"
        "for _ in range(5):\n"
        "    with runner._run_lock(Path(sys.argv[1])):\n"
        "        start = time.time(); time.sleep(0.02)\n"
        "        with open(sys.argv[2], 'a') as f: f.write(f'{start} {time.time()}\\n')\n"
    )
    processes = [subprocess.Popen([sys.executable, "-c", code, str(lock), str(log)]) for _ in range(4)]
    assert all(p.wait(timeout=120) == 0 for p in processes)
    holds = sorted(tuple(map(float, line.split())) for line in log.read_text().splitlines())
    assert len(holds) == 20
    assert all(end <= next_start for (_, end), (next_start, _) in itertools.pairwise(holds))
    assert not lock.exists()


def test_a_run_that_another_process_finishes_while_this_one_waits_is_reused(tmp_path):
    spec = tiny(n_timesteps=1000)
    first = run(spec, tmp_path / "elsewhere")
    process, _ = _holder(tmp_path / f"{spec.key}.lock", 30.0)

    def finish_then_exit() -> None:  # the holder's work: the finished run appears, then it lets go
        time.sleep(0.3)
        shutil.copytree(tmp_path / "elsewhere" / spec.key, tmp_path / spec.key)
        process.kill()

    threading.Thread(target=finish_then_exit, daemon=True).start()
    reused = run(spec, tmp_path)
    assert reused.as_dict() == first.as_dict()  # loaded, not trained again


def test_atomic_write_gives_a_new_file_plain_permissions_and_keeps_an_old_files(tmp_path):
    import os
    import stat

    old_umask = os.umask(0o022)
    try:
        new = tmp_path / "new.json"
        runner.atomic_write(new, "{}")
        assert stat.S_IMODE(new.stat().st_mode) == 0o644  # not the 0600 of a temporary file
        kept = tmp_path / "kept.json"
        kept.write_text("old")
        kept.chmod(0o640)
        runner.atomic_write(kept, "new")
        assert kept.read_text() == "new"
        assert stat.S_IMODE(kept.stat().st_mode) == 0o640
        assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.json", "new.json"]  # no temporary file left
    finally:
        os.umask(old_umask)


@pytest.mark.parametrize("algo", ["foster_ac", "q_learning"])
def test_a_runs_training_time_leaves_out_its_tensorboard_pictures(tmp_path, monkeypatch, algo):
    """The clocks stand still except while a picture is drawn (100 s a picture): a run with TensorBoard on records
    no training time at all, so the pictures are left out of it as the checks are (FosterAC and the tabular
    learners draw a value map at every TensorBoard dump; SB3's learners log numbers only)."""
    from sb3_mac import callbacks, drawing_clock, plotting

    clock = [0.0]

    def now():
        return np.array((clock[0], clock[0]))

    def picture(model, env, title=None):
        clock[0] += 100.0
        return None

    monkeypatch.setattr(drawing_clock, "now", now)
    monkeypatch.setattr(callbacks, "now", now)
    monkeypatch.setattr(plotting, "throttled_policy_map_image", picture)
    spec = tiny(algo=algo, n_timesteps=3000, seed=3)
    outcome = run_all([spec], tmp_path, workers=0, progress=False, tensorboard=True)
    (result,) = outcome.results
    assert clock[0] >= 100.0, "no picture was drawn: the test would show nothing"
    assert result.train_cpu_time and set(result.train_cpu_time) == {0.0}
    assert set(result.train_wall_clock) == {0.0}


def test_the_run_recorder_refuses_an_evaluator_that_stops_training_itself():
    """Only the recorder stops a run (by the solve rule): an evaluator that stops at its first solved check would
    cut the confirming and post-solve checks short."""
    from mac_envs import CameraGridEnv
    from sb3_mac.callbacks import ExhaustiveEvalCallback, RunRecorder

    evaluator = ExhaustiveEvalCallback(CameraGridEnv(grid=(3, 3)), stop_when_solved=True)
    with pytest.raises(ValueError, match="the evaluator must not stop training itself"):
        RunRecorder(evaluator, True, 0.05, 2, 5, 1000)
    assert RunRecorder(ExhaustiveEvalCallback(CameraGridEnv(grid=(3, 3))), True, 0.05, 2, 5, 1000).budget == 1000
