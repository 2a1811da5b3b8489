"""Many robot trials at once: those a record holds are reused, the rest run through the runner's one executor
(:func:`run_trials`) and are appended to the record as each finishes.

How trials are run, not what a trial computes: this module is in no trial's code key
(:func:`~sb3_mac.experiments.robot_trials.trial_code_key`), so a change to the executor does not run recorded trials
again.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from sb3_mac.experiments.robot_trials import TrialRecord, TrialResult, TrialSpec, run_trial
from sb3_mac.mac.robot import RobotFactory

#: Trials fewer than this run in this process (starting worker processes would take longer).
MIN_TRIALS_FOR_WORKERS = 8


def _run_job(job: tuple[TrialSpec, RobotFactory | None]) -> TrialResult:
    """A worker's job: one trial (importable, for the executor)."""
    spec, make_robot = job
    return run_trial(spec, make_robot)


def run_order(specs: Iterable[TrialSpec]) -> list[TrialSpec]:
    """The order trials run in: a first seed of every table first (so a time-limited run covers every
    table), fine-tuning last; otherwise as given.

    :param specs: the trials.
    """
    return sorted(specs, key=lambda s: (s.start.seed > 0, s.kind == "finetune"))


def run_trials(
    specs: Sequence[TrialSpec],
    record: TrialRecord,
    workers: int | Any = 2,
    deadline: float = math.inf,
    make_robot: RobotFactory | None = None,
    progress: bool = True,
    on_result: Callable[[TrialSpec, TrialResult], None] | None = None,
    keep_order: bool = False,
) -> dict[TrialSpec, TrialResult]:
    """Every trial's result: those in ``record`` reused, the rest run through the runner's one executor
    (:func:`sb3_mac.experiments.runner.map_in_workers`) and appended to ``record`` by this process.

    :param specs: the trials (duplicates run once).
    :param record: the trial record.
    :param workers: an :class:`~sb3_mac.experiments.executor.Executor`, or a number of local worker
        processes; with ``workers <= 1`` or fewer than :data:`MIN_TRIALS_FOR_WORKERS` trials to run, they run
        in this process.
    :param deadline: a :func:`time.perf_counter` time after which no trial starts (those running then are
        finished and kept); the result then lacks the trials not run.
    :param make_robot: the robot factory of every trial; default each spec's :func:`default_factory`.
        Must be picklable when trials run in workers.
    :param progress: show a progress bar.
    :param on_result: called with each newly finished trial.
    :param keep_order: run the trials in the order given (the caller's priorities) instead of :func:`run_order`.
    :raises RuntimeError: if trials failed (the finished ones are kept in the record), naming them.
    """
    from tqdm import tqdm

    from sb3_mac.experiments.code_key import source_commit
    from sb3_mac.experiments.runner import map_in_workers

    specs = list(dict.fromkeys(specs))
    commit = source_commit()
    done = {spec: record.get(spec) for spec in specs if spec in record}
    todo = [spec for spec in (specs if keep_order else run_order(specs)) if spec not in done]
    if isinstance(workers, int) and not isinstance(workers, bool):
        if workers < 0:
            raise ValueError(f"workers must be an integer >= 0 or an Executor, got {workers!r}")
        workers = 0 if workers <= 1 or len(todo) < MIN_TRIALS_FOR_WORKERS else workers
    failures = []
    if time.perf_counter() > deadline:
        todo = []
    with tqdm(total=len(specs), initial=len(done), desc="robot trials", disable=not progress) as bar:
        jobs = map_in_workers(
            _run_job, [(spec, make_robot) for spec in todo], workers, lambda: time.perf_counter() > deadline
        )
        try:
            for (spec, _), output in jobs:
                if isinstance(output, BaseException):
                    failures.append(f"{spec.kind} {spec.profile} {spec.start}: {type(output).__name__}: {output}")
                else:
                    output = dataclasses.replace(output, commit=commit)
                    record.add(spec, output)
                    done[spec] = output
                    if on_result is not None:
                        on_result(spec, output)
                bar.update()
        finally:
            jobs.close()  # start nothing more
    if failures:
        raise RuntimeError("robot trials failed (finished trials are kept):\n" + "\n".join(failures))
    return {spec: done[spec] for spec in specs if spec in done}
