"""Tuning's studies (``scripts/tune.py``): one Optuna study per learner and env, each trial one run of the
experiment runner under the comparison's solve rule, scored by :func:`~sb3_mac.experiments.tuning.score`, and the
round-robin over the studies in the runner's worker pool (:func:`tune`).

The zoo configs written from the studies are :mod:`~sb3_mac.experiments.tuning_configs`'s, their document
:mod:`~sb3_mac.experiments.tuning_report`'s.
"""

from __future__ import annotations

import argparse
import contextlib
import tempfile
import time
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna

from sb3_mac.experiments.arguments import at_least, existing_input, quick_fixes
from sb3_mac.experiments.executor import Executor, executor_for
from sb3_mac.experiments.learner_runs import learner_spec
from sb3_mac.experiments.learners import BUDGET, LEARNERS, TUNING_SEED, Learner, parse_task
from sb3_mac.experiments.runner import display_path, map_in_workers, run
from sb3_mac.experiments.tuning import DEFAULTS_ATTR, score

#: The envs the learners are tuned on (their configs are reused at every other size).
TUNING_ENVS = ("CameraGrid-v0:20x20", "NavigationGrid-v0:21x21")
#: The states of a finished trial: complete, pruned, failed.
FINISHED = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)


#: The flags ``scripts/tune.py --quick`` sets itself: given with ``--quick``, they are refused.
QUICK_FIXES = {
    "--learners": "a2c", "--envs": "CameraGrid-v0:5x5", "--n-trials": "2", "--n-timesteps": "2,000", "--chunk": "2",
    "--n-startup-trials": "1", "--storage": "a temporary file", "--output": "a temporary file",
    "--log-folder": "a temporary folder", "--write-configs": "off", "--rescore": "off",
}  # fmt: skip


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace, root: Path) -> None:
    """Refuse a bad command line of ``scripts/tune.py`` before any work starts, ``--quick`` included: trials,
    steps, the budget, the chunk and ``--min-trials`` below 1, workers, start-up trials, warm-up steps and the seed
    below 0, an ``env:NXxNY`` entry that names no grid env, a flag ``--quick`` fixes (:data:`QUICK_FIXES`), and
    ``--report-only`` over a ``--storage`` that does not exist (relative paths are below ``root``).

    :raises ValueError: one line naming the flag and its value.
    """
    at_least(args, 1, "--n-trials", "--n-timesteps", "--budget", "--chunk", "--min-trials")
    at_least(args, 0, "--workers", "--n-startup-trials", "--n-warmup-steps", "--seed")
    for entry in args.envs:
        try:
            parse_task(entry)
        except ValueError as error:
            raise ValueError(f"--envs: {error}") from None
    quick_fixes(parser, args, QUICK_FIXES)
    storage_path = args.storage if args.storage.is_absolute() else root / args.storage
    if args.report_only and not args.quick:
        existing_input(storage_path, "--storage", "the studies' SQLite storage the report is made from")


@dataclass(frozen=True)
class TuningSettings:
    """How every study is tuned (the command line of ``scripts/tune.py``).

    :param storage: the Optuna storage's URL (``sqlite:///<storage_path>``, or another RDB's: ``--storage-url``).
    :param storage_path: its SQLite file (unused with another RDB's URL).
    :param log_folder: where each study's log goes.
    :param n_trials: finished trials per study.
    :param n_timesteps: the env-step cap of every trial; None: each learner's protocol's
        (:attr:`~sb3_mac.experiments.learners.Learner.tuning_protocol`, :meth:`cap`).
    :param budget: the comparison's env-step budget (the configs' ``n_timesteps``).
    :param seed: the seed of every trial.
    :param n_startup_trials: random trials before TPE, and the pruner's start-up trials.
    :param n_warmup_steps: no pruning before this many env steps.
    :param chunk: trials per study before moving to the next study.
    :param min_trials: ``write_configs`` writes only studies with this many finished trials (None: ``n_trials``).
    """

    storage: str
    storage_path: Path
    log_folder: Path
    n_trials: int = 20
    n_timesteps: int | None = None
    budget: int = BUDGET
    seed: int = TUNING_SEED
    n_startup_trials: int = 5
    n_warmup_steps: int = 10_000
    chunk: int = 5
    min_trials: int | None = None

    def storage_label(self, root: Path) -> str:
        """How documents name the storage: the SQLite file relative to ``root``, or another RDB's URL without its
        password.

        :param root: the repository.
        """
        if self.storage.startswith("sqlite:"):
            return display_path(self.storage_path, root)
        from sqlalchemy.engine import make_url

        return make_url(self.storage).render_as_string(hide_password=True)

    def cap(self, learner: Learner) -> int:
        """The env-step cap of a trial of ``learner``: :attr:`n_timesteps`, or its tuning protocol's.

        :param learner: the learner.
        """
        return self.n_timesteps if self.n_timesteps is not None else learner.tuning_protocol.cap

    @property
    def configs_min_trials(self) -> int:
        """The finished trials a study needs before its choice is written."""
        return self.n_trials if self.min_trials is None else self.min_trials


class WidenedTrial:
    """An Optuna trial whose ``suggest_categorical`` offers ``choices[name]`` in place of the sampler's own
    choices for those names (:attr:`Learner.choices`); everything else is the trial's."""

    def __init__(self, trial: optuna.Trial, choices: dict[str, tuple]) -> None:
        self._trial, self._choices = trial, choices

    def suggest_categorical(self, name: str, choices):
        return self._trial.suggest_categorical(name, list(self._choices.get(name, choices)))

    def __getattr__(self, name: str):
        return getattr(self._trial, name)


def sampled_hyperparams(learner: Learner, params: dict[str, Any] | None, trial: optuna.Trial | None) -> dict[str, Any]:
    """The learner's hyperparameters from a trial being sampled (``trial``) or a finished trial's ``params``.

    :param learner: the learner.
    :param params: a finished trial's Optuna params (when ``trial`` is None).
    :param trial: a trial being sampled, or None.
    """
    import rl_zoo3.hyperparams_opt as opt

    from sb3_mac.zoo import register

    register()
    if trial is not None:
        n_envs = trial_n_envs(learner, None, trial)
        trial = WidenedTrial(trial, dict(learner.choices)) if learner.choices else trial
        hyperparams = opt.HYPERPARAMS_SAMPLER[learner.algo](
            trial, 4, n_envs, {"using_her_replay_buffer": False, "her_kwargs": {}}
        )
    else:
        params = {k: v for k, v in (params or {}).items() if k != N_ENVS_PARAM}  # not a constructor argument
        hyperparams = opt.HYPERPARAMS_CONVERTER[learner.algo](params)
    return dict(hyperparams)


#: The Optuna param of a learner's training envs, where they are tuned (:attr:`Learner.n_envs_choices`).
N_ENVS_PARAM = "n_envs"


def trial_n_envs(learner: Learner, params: dict[str, Any] | None, trial: optuna.Trial | None = None) -> int:
    """The training envs of a trial of ``learner``: sampled (``trial``) or read from a finished trial's ``params``
    where it tunes them (:attr:`Learner.n_envs_choices`), else its fixed :attr:`Learner.n_envs`.

    :param learner: the learner.
    :param params: a finished trial's Optuna params (when ``trial`` is None).
    :param trial: a trial being sampled, or None.
    """
    if not learner.n_envs_choices:
        return learner.n_envs
    if trial is not None:
        return int(trial.suggest_categorical(N_ENVS_PARAM, list(learner.n_envs_choices)))
    return int((params or {}).get(N_ENVS_PARAM, learner.n_envs))


def defaults_n_envs(learner: Learner) -> int:
    """The training envs the defaults are scored on in a study: 1 (SB3's default, the comparison's ``defaults``
    row) where the learner tunes them, else its fixed :attr:`Learner.n_envs`.

    :param learner: the learner.
    """
    return 1 if learner.n_envs_choices else learner.n_envs


def fixed_params(learner: Learner) -> dict[str, Any]:
    """The Optuna params the learner fixes (FosterAC's ``mode``).

    :param learner: the learner.
    """
    return {k: v for k, v in learner.fixed.get("policy_kwargs", {}).items() if k == "mode"}


def constructor_defaults(algo: str) -> dict[str, Any]:
    """The keyword defaults of a zoo algorithm's constructor.

    :param algo: a zoo algorithm name.
    """
    import inspect

    from rl_zoo3 import ALGOS

    from sb3_mac.zoo import register

    register()
    parameters = inspect.signature(ALGOS[algo].__init__).parameters.values()
    return {p.name: p.default for p in parameters if p.default is not inspect.Parameter.empty}


def first_update(algo: str, hyperparams: dict[str, Any], n_envs: int) -> int:
    """The env steps a run of ``algo`` takes before its first update (so before its error can say anything of its
    hyperparameters): PPO and A2C one rollout, ``n_steps * n_envs``; DQN ``max(learning_starts, train_freq)``
    env steps (its ``train_freq`` in steps, per env); every other learner updates online, from its first step.

    :param algo: the zoo algorithm.
    :param hyperparams: the run's hyperparameters (over the constructor's defaults).
    :param n_envs: its training envs.
    """
    if algo not in ("ppo", "a2c", "dqn"):
        return 1
    values = {**constructor_defaults(algo), **hyperparams}
    if algo in ("ppo", "a2c"):
        return int(values["n_steps"]) * n_envs
    freq = values["train_freq"]
    freq = freq[0] if isinstance(freq, (tuple, list)) else freq  # (n, "step")
    return max(int(values["learning_starts"]), int(freq) * n_envs)


def objective(
    trial: optuna.Trial, learner: Learner, env_id: str, grid: tuple[int, int], settings: TuningSettings
) -> float:
    """One trial: a run with the solve rule; every check's error goes to the pruner.

    :param trial: the trial.
    :param learner: the learner.
    :param env_id: the env.
    :param grid: its grid.
    :param settings: the tuning.
    """
    base = sampled_hyperparams(learner, None, trial)
    n_envs, protocol, cap = trial_n_envs(learner, trial.params), learner.tuning_protocol, settings.cap(learner)
    spec = learner_spec(learner, env_id, grid, settings.seed, cap, base=base, n_envs=n_envs, rule=protocol.rule)
    pruned = []
    # No check is reported (so none can prune) before the trial's first update: before it, its error is its
    # initial policy's, whatever its hyperparameters.
    report_from = max(settings.n_warmup_steps, first_update(learner.algo, dict(spec.hyperparams), spec.n_envs))
    trial.set_user_attr("prunable_from", report_from)

    def on_check(steps: int, result) -> bool:
        if steps <= report_from:
            return True
        trial.report(result.error, steps)
        if trial.should_prune():
            pruned.append(steps)
            return False
        return True

    with tempfile.TemporaryDirectory(prefix="tune_trial_") as results:  # the trial's run: only its result is kept
        try:
            result = run(spec, results, on_check=on_check)
        except Exception as error:
            trial.set_user_attr("error", f"{type(error).__name__}: {error}")  # a failed trial counts as tried
            raise
    trial.set_user_attr("steps_to_solve", result.steps_to_solve)
    trial.set_user_attr("final_error", result.final_error)
    trial.set_user_attr("env_steps", result.num_timesteps)
    trial.set_user_attr("train_seconds", result.train_time)
    stop = f", pruned at {pruned[0]}" if pruned else ""
    print(f"trial {trial.number}: {spec.hyperparams} -> steps-to-solve {result.steps_to_solve}, "
          f"final error {result.final_error:.3f}{stop}", flush=True)  # fmt: skip
    if pruned:
        raise optuna.TrialPruned(f"error {result.final_error:.3f} at {pruned[0]} env steps")
    return score(result.steps_to_solve, result.final_error, cap)


def defaults_outcome(learner: Learner, env_id: str, grid: tuple[int, int], settings: TuningSettings) -> dict[str, Any]:
    """The learner's constructor defaults, on :func:`defaults_n_envs` training envs, run as a trial is (seed, cap,
    solve rule).

    :param learner: the learner.
    :param env_id: the env.
    :param grid: its grid.
    :param settings: the tuning.
    """
    cap, n_envs, rule = settings.cap(learner), defaults_n_envs(learner), learner.tuning_protocol.rule
    spec = learner_spec(learner, env_id, grid, settings.seed, cap, n_envs=n_envs, rule=rule)
    with tempfile.TemporaryDirectory(prefix="tune_defaults_") as results:
        result = run(spec, results)
    return {
        "n_envs": n_envs,
        "score": score(result.steps_to_solve, result.final_error, cap),
        "steps_to_solve": result.steps_to_solve,
        "final_error": result.final_error,
        "env_steps": result.num_timesteps,
    }


def storage(url: str) -> optuna.storages.RDBStorage:
    """The RDB storage, with heartbeats: a trial left running by a killed process is failed on resume.

    :param url: the storage's URL.
    """
    return optuna.storages.RDBStorage(url, heartbeat_interval=60, grace_period=180)


def load_or_create(name: str, settings: TuningSettings) -> optuna.Study:
    """The study named ``name`` in the tuning's storage, created if it is not there yet.

    :param name: the study's name.
    :param settings: the tuning (its storage).
    """
    return optuna.create_study(
        study_name=name, storage=storage(settings.storage), direction="minimize", load_if_exists=True
    )


def counted(trial: optuna.trial.FrozenTrial) -> bool:
    """Whether a trial counts against the study's budget: complete, pruned, or failed by its training
    (not one left running by a killed process, which Optuna's heartbeat marks failed: that one is run again).

    :param trial: a trial of a study.
    """
    return trial.state in FINISHED[:2] or (trial.state == FINISHED[2] and "error" in trial.user_attrs)


def finished(study: optuna.Study) -> int:
    """How many of the study's trials count against its budget (:func:`counted`).

    :param study: the study.
    """
    return sum(counted(t) for t in study.get_trials(deepcopy=False))


def run_chunk(job: tuple) -> int:
    """Up to ``chunk`` more trials of one study (in a worker, output appended to its log).

    Several workers may run chunks of one study at once, against its shared RDB storage: ``tune`` gives each a
    share of the trials the study still lacks, so together they never run more than it asked for, and each
    worker's sampler gets a seed of its own (``index``), so two workers do not draw the same parameters.

    :param job: ``(learner, env:NXxNY, chunk, settings)`` or ``(learner, env:NXxNY, chunk, settings, index)``,
        ``index`` the worker's place among those running chunks of this study now (default 0).
    :return: the study's finished trials.
    """
    label, task, chunk, settings, *rest = job
    index = rest[0] if rest else 0
    learner, (env_id, grid) = LEARNERS[label], parse_task(task)
    name = learner.study_name(env_id, grid)
    log = settings.log_folder / f"{name}.log"
    with open(log, "a") as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study = load_or_create(name, settings)
        if DEFAULTS_ATTR not in study.user_attrs:  # once per study, before its trials or after them
            print(f"{time.strftime('%H:%M:%S')} {name}: running the defaults", flush=True)
            study.set_user_attr(DEFAULTS_ATTR, defaults_outcome(learner, env_id, grid, settings))
            print(f"defaults: {study.user_attrs[DEFAULTS_ATTR]}", flush=True)
        done = finished(study)
        todo = min(chunk, settings.n_trials - done)
        if todo <= 0:
            return done
        study.sampler = optuna.samplers.TPESampler(
            n_startup_trials=settings.n_startup_trials, seed=zlib.crc32(name.encode()) + done + SEED_STRIDE * index
        )
        if fixed_params(learner):
            study.sampler = optuna.samplers.PartialFixedSampler(fixed_params(learner), study.sampler)
        study.pruner = optuna.pruners.MedianPruner(
            n_startup_trials=settings.n_startup_trials, n_warmup_steps=settings.n_warmup_steps
        )
        print(f"{time.strftime('%H:%M:%S')} {name}: {done} trials finished, running {todo} more", flush=True)
        study.optimize(
            lambda trial: objective(trial, learner, env_id, grid, settings),
            n_trials=todo,
            catch=(Exception,),
            gc_after_trial=True,
        )
        return finished(study)


#: Added to a sampler's seed per worker of one study (:func:`run_chunk`'s ``index``).
SEED_STRIDE = 1_000_003


def chunk_jobs(
    pending: Sequence[tuple[str, str]], settings: TuningSettings, capacity: int, rounds: int | None = 1
) -> list[tuple]:
    """The jobs of the next ``rounds`` rounds (None: as many as it takes every study to its trials), planned now
    from the storage as if each round's trials finished. A round gives each unfinished study ``capacity //
    len(unfinished)`` workers (at least one), each with a share of at most ``settings.chunk`` of the trials the
    study still lacks, the shares summing to no more than those; a study whose defaults have not run yet gets one
    job, of no trials (one worker runs the defaults alone, so that no chunk of trials waits behind them), and is
    planned again once they have. Each job of a study has an
    index of its own (its place among the study's jobs), so that two of its jobs running at once seed their
    samplers apart (:func:`run_chunk`).

    :param pending: the unfinished studies, ``(learner, env:NXxNY)``.
    :param settings: the tuning.
    :param capacity: how many jobs the executor runs at once.
    :param rounds: how many rounds to plan (1: the next one).
    """
    missing, new = {}, set()
    for study in pending:
        stored = _stored_study(study, settings.storage)
        lacking = settings.n_trials - (finished(stored) if stored is not None else 0)
        missing[study] = max(lacking, 1)  # a finished study still gets one job: it runs missing defaults
        if not _has_defaults(stored):
            new.add(study)
    jobs, planned, done_rounds = [], dict.fromkeys(pending, 0), 0
    while rounds is None or done_rounds < rounds:
        active = [study for study in pending if missing[study] > 0]
        if not active:
            break
        per_study = max(1, capacity // len(active))
        for study in active:
            if study in new:  # its defaults alone: share 0
                jobs.append((*study, 0, settings, planned[study]))
                planned[study] += 1
                missing[study] = 0
                continue
            workers = per_study
            base, extra = divmod(missing[study], workers)
            shares = [min(settings.chunk, base + (index < extra)) for index in range(workers)]
            for share in filter(None, shares):
                jobs.append((*study, share, settings, planned[study]))
                planned[study] += 1
            missing[study] -= sum(shares)
        done_rounds += 1
    return jobs


def _stored_study(study: tuple[str, str], storage: str) -> optuna.Study | None:
    """``study``, ``(learner, env:NXxNY)``, as the storage (its URL) holds it, or None where it holds no such study."""
    try:
        return optuna.load_study(study_name=LEARNERS[study[0]].study_name(*parse_task(study[1])), storage=storage)
    except KeyError:
        return None


def _has_defaults(stored: optuna.Study | None) -> bool:
    """Whether a stored study (None: not stored) holds its defaults' outcome."""
    return stored is not None and DEFAULTS_ATTR in stored.user_attrs


def _jobs(pending: Sequence[tuple[str, str]], settings: TuningSettings, capacity: int) -> Iterator[tuple]:
    """Every chunk of :func:`chunk_jobs`, taken lazily by the executor; once they are all handed out, the chunks of
    each study whose defaults have run since (its first job), so that its trials need not wait for the slowest
    chunk of the others. A study whose defaults are still running is planned by ``tune``'s next pass."""
    new = [study for study in pending if not _has_defaults(_stored_study(study, settings.storage))]
    yield from chunk_jobs(pending, settings, capacity, None)
    ready = [study for study in new if _has_defaults(_stored_study(study, settings.storage))]
    if ready:
        yield from chunk_jobs(ready, settings, capacity, None)


def tune(tasks: Sequence[tuple[str, str]], settings: TuningSettings, workers: int | Executor) -> None:
    """Run every study to ``settings.n_trials`` finished trials: every chunk planned at once, round-robin over the
    studies (:func:`chunk_jobs`; with more workers than studies, several workers share a study, against its
    storage), and handed to the executor as workers free up, so that no worker waits for another study's slow
    chunk. A study whose defaults had not run is planned again once they have; a study whose chunk fails is
    reported and left.

    :param tasks: ``(learner, env:NXxNY)`` pairs.
    :param settings: the tuning.
    :param workers: worker processes, or an executor (the Ray executor: Optuna workers as Ray tasks).
    """
    from sb3_mac.zoo.train import prepare_optuna_storage

    prepare_optuna_storage(settings.storage)
    executor = executor_for(workers)
    capacity = executor.capacity() if hasattr(executor, "capacity") else 1
    pending = list(tasks)
    while pending:
        reached: dict[tuple[str, str], int] = {}
        failed = set()
        for (label, task, *_), output in map_in_workers(run_chunk, _jobs(pending, settings, capacity), executor):
            if isinstance(output, BaseException):
                print(f"{label} {task}: {type(output).__name__}: {output}", flush=True)
                failed.add((label, task))
                continue
            print(f"{time.strftime('%H:%M:%S')} {label} {task}: {output} finished trials", flush=True)
            reached[(label, task)] = max(output, reached.get((label, task), 0))
        pending = [study for study in pending if study not in failed and reached.get(study, 0) < settings.n_trials]


def load_studies(tasks: Sequence[tuple[str, str]], storage: str) -> dict[tuple[str, str], optuna.Study]:
    """The studies of ``tasks`` that exist in the storage.

    :param tasks: ``(learner, env:NXxNY)`` pairs.
    :param storage: the storage's URL.
    """
    stored = {task: _stored_study(task, storage) for task in tasks}
    return {task: study for task, study in stored.items() if study is not None}
