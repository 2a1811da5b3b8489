"""Tune every learner of the comparison with Optuna on the same budget, resumably, and record the outcome.

    python scripts/tune.py                          # every learner on both envs, up to 20 trials per study
    python scripts/tune.py --learners ppo dqn --envs CameraGrid-v0:20x20 --n-trials 30
    python scripts/tune.py --report-only            # regenerate docs/tuning_results.md from the storage
    python scripts/tune.py --report-only --write-configs   # and write the winners into zoo_configs/
    python scripts/tune.py --quick                  # a tiny end-to-end check in a throw-away storage

One Optuna study per learner (``sb3_mac.experiments.learners``) and env, all in one SQLite storage
(``zoo_configs/optuna/tuning.db`` by default, a path relative to the repository, committed with the
configs). Every study gets the same budget: ``--n-trials`` finished trials (complete, pruned or
failed; a study that has them already gets no more, so an interrupted tuning resumes where it
stopped), each trial one training of at most ``--n-timesteps`` env steps on seed ``--seed`` (not one
of the comparison's seeds), the TPE sampler and the median pruner. The search spaces are the zoo's
own samplers (``rl_zoo3.hyperparams_opt``; FosterAC's is ``sb3_mac/zoo/hyperparams_opt.py``) over
the learner's defaults, widened where they leave out SB3's default (A2C's ``n_steps``, which the zoo
starts at 32, goes down to 5: ``Learner.choices``; such a study's name ends in ``-widened``); what
defines a learner (its ``n_envs``, the place-cell extractor, FosterAC's mode) is fixed.

Each trial is a run of the experiment runner with the comparison's solve rule: the exhaustive error
is checked every 1,000 env steps below 20,000 and every 5,000 after, and the run stops once solved
(error <= 0.05 with every start reaching the goal) and confirmed at the next check. The error of
every check is reported to the median pruner. The objective, minimised, ranks every trial:

- a solved trial scores its steps-to-solve;
- an unsolved one scores ``cap * (1 + e / (1 + e))`` with ``e`` its final exhaustive error: above
  every solved trial, and lower the closer it came.

Each study also scores the learner's constructor defaults, on its training envs, under the same
protocol (once, before its first chunk of trials, or on the next invocation for a study that has its
trials already); the outcome is kept in the study (``sb3_mac.experiments.tuning``).

Studies run one after another in chunks of ``--chunk`` trials, round-robin over the studies (so an
interrupted tuning has tried every learner), each study in a worker process of the experiment
runner's pool (``--workers``). ``--write-configs`` writes each study's choice into the entry for its
env of ``zoo_configs/<learner>.yml``: its best trial (the fastest to solve, or, when none solved, the
closest), or the defaults where they scored lower, so that no tuned config is one the tuning saw do
worse than the defaults. DQN's ``exploration_fraction`` is rescaled there so that exploration ends at
the same env step under the comparison's budget (``--budget``) as in the trial.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import tempfile
import time
import zlib
from pathlib import Path
from typing import Any

import optuna
import yaml

from sb3_mac.experiments.learners import (
    BUDGET,
    COARSE_EVAL_FREQ,
    COARSE_EVAL_FROM,
    EVAL_FREQ,
    LEARNERS,
    TUNING_CAP,
    TUNING_SEED,
    TUNING_STORAGE,
    Learner,
    parse_task,
)
from sb3_mac.experiments.runner import DEFAULT_POLICIES, add_runner_arguments, display_path, map_in_workers, run
from sb3_mac.experiments.tuning import DEFAULTS_ATTR, Choice, choice, score

ROOT = Path(__file__).resolve().parents[1]
#: The envs the learners are tuned on (their configs are reused at every other size).
TUNING_ENVS = ("CameraGrid-v0:20x20", "NavigationGrid-v0:21x21")
#: Baselines first, FosterAC last.
TUNING_ORDER = ("ppo", "a2c", "dqn", "ppo_placecells", "dqn_placecells", "foster_ac_population", "foster_ac_winner")
FINISHED = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)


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
    """The learner's hyperparameters from a trial being sampled (``trial``) or a finished trial's ``params``."""
    import rl_zoo3.hyperparams_opt as opt

    from sb3_mac.zoo import register

    register()
    if trial is not None:
        trial = WidenedTrial(trial, dict(learner.choices)) if learner.choices else trial
        hyperparams = opt.HYPERPARAMS_SAMPLER[learner.algo](
            trial, 4, learner.n_envs, {"using_her_replay_buffer": False, "her_kwargs": {}}
        )
    else:
        hyperparams = opt.HYPERPARAMS_CONVERTER[learner.algo](dict(params or {}))
    return dict(hyperparams)


def fixed_params(learner: Learner) -> dict[str, Any]:
    """The Optuna params the learner fixes (FosterAC's ``mode``)."""
    return {k: v for k, v in learner.fixed.get("policy_kwargs", {}).items() if k == "mode"}


def objective(trial: optuna.Trial, learner: Learner, env_id: str, grid: tuple[int, int], args) -> float:
    """One trial: a run with the solve rule; every check's error goes to the pruner."""
    spec = learner.spec(env_id, grid, args.seed, args.n_timesteps, base=sampled_hyperparams(learner, None, trial))
    pruned = []

    def on_check(steps: int, result) -> bool:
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
    return score(result.steps_to_solve, result.final_error, args.n_timesteps)


def defaults_outcome(learner: Learner, env_id: str, grid: tuple[int, int], args) -> dict[str, Any]:
    """The learner's constructor defaults, on its training envs, run as a trial is (seed, cap, solve rule)."""
    spec = learner.spec(env_id, grid, args.seed, args.n_timesteps)
    with tempfile.TemporaryDirectory(prefix="tune_defaults_") as results:
        result = run(spec, results)
    return {
        "score": score(result.steps_to_solve, result.final_error, args.n_timesteps),
        "steps_to_solve": result.steps_to_solve,
        "final_error": result.final_error,
        "env_steps": result.num_timesteps,
    }


def storage(url: str) -> optuna.storages.RDBStorage:
    """The RDB storage, with heartbeats: a trial left running by a killed process is failed on resume."""
    return optuna.storages.RDBStorage(url, heartbeat_interval=60, grace_period=180)


def load_or_create(name: str, args) -> optuna.Study:
    return optuna.create_study(
        study_name=name, storage=storage(args.storage), direction="minimize", load_if_exists=True
    )


def counted(trial: optuna.trial.FrozenTrial) -> bool:
    """Whether a trial counts against the study's budget: complete, pruned, or failed by its training
    (not one left running by a killed process, which Optuna's heartbeat marks failed: that one is run again)."""
    return trial.state in FINISHED[:2] or (trial.state == FINISHED[2] and "error" in trial.user_attrs)


def finished(study: optuna.Study) -> int:
    return sum(counted(t) for t in study.get_trials(deepcopy=False))


def run_chunk(job: tuple[str, str, int, argparse.Namespace]) -> int:
    """Up to ``chunk`` more trials of one study (in a worker, output appended to its log).

    :return: the study's finished trials.
    """
    label, task, chunk, args = job
    learner, (env_id, grid) = LEARNERS[label], parse_task(task)
    name = learner.study_name(env_id, grid)
    log = args.log_folder / f"{name}.log"
    with open(log, "a") as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study = load_or_create(name, args)
        if DEFAULTS_ATTR not in study.user_attrs:  # once per study, before its trials or after them
            print(f"{time.strftime('%H:%M:%S')} {name}: running the defaults", flush=True)
            study.set_user_attr(DEFAULTS_ATTR, defaults_outcome(learner, env_id, grid, args))
            print(f"defaults: {study.user_attrs[DEFAULTS_ATTR]}", flush=True)
        done = finished(study)
        todo = min(chunk, args.n_trials - done)
        if todo <= 0:
            return done
        study.sampler = optuna.samplers.TPESampler(
            n_startup_trials=args.n_startup_trials, seed=zlib.crc32(name.encode()) + done
        )
        if fixed_params(learner):
            study.sampler = optuna.samplers.PartialFixedSampler(fixed_params(learner), study.sampler)
        study.pruner = optuna.pruners.MedianPruner(
            n_startup_trials=args.n_startup_trials, n_warmup_steps=args.n_warmup_steps
        )
        print(f"{time.strftime('%H:%M:%S')} {name}: {done} trials finished, running {todo} more", flush=True)
        study.optimize(
            lambda trial: objective(trial, learner, env_id, grid, args),
            n_trials=todo,
            catch=(Exception,),
            gc_after_trial=True,
        )
        return finished(study)


def chosen_entry(learner: Learner, chosen: Choice, env_id: str, grid: tuple[int, int], args) -> dict[str, Any]:
    """The zoo config entry of a study's choice (a trial's sample, or the constructor's defaults), for the
    comparison's budget."""
    if chosen.source == "trial":
        hyperparams = sampled_hyperparams(learner, chosen.params, None)
    else:  # the defaults; DQN's exploration_fraction is a fraction of the budget, so it is written out
        hyperparams = {k: v for k, v in constructor_defaults(learner.algo).items() if k == "exploration_fraction"}
    hyperparams.update(learner.overrides(grid, hyperparams))
    if "exploration_fraction" in hyperparams:  # a fraction of the budget: keep the env step at which it ends
        hyperparams["exploration_fraction"] = hyperparams["exploration_fraction"] * args.n_timesteps / args.budget
    entry = {"env_kwargs": {"grid": list(grid)}, "n_envs": learner.n_envs, "n_timesteps": args.budget}
    entry["policy"] = DEFAULT_POLICIES.get(learner.algo, "MlpPolicy")
    entry.update(hyperparams)
    return entry


def constructor_defaults(algo: str) -> dict[str, Any]:
    """The keyword defaults of a zoo algorithm's constructor."""
    import inspect

    from rl_zoo3 import ALGOS

    from sb3_mac.zoo import register

    register()
    parameters = inspect.signature(ALGOS[algo].__init__).parameters.values()
    return {p.name: p.default for p in parameters if p.default is not inspect.Parameter.empty}


def write_configs(studies: dict[tuple[str, str], optuna.Study], args, root: Path = ROOT) -> list[Path]:
    """Each study's choice (:func:`~sb3_mac.experiments.tuning.choice`: its best trial, or the defaults where
    they scored lower) into the entry for its env of ``<root>/zoo_configs/<learner>.yml`` (other entries kept),
    once the study has ``args.min_trials`` finished trials and a complete trial or a defaults outcome.

    The best trial is the best by the objective, solved or not: a study none of whose trials solved
    within the cap still found its lowest final error, and the config file says it did not solve.
    """
    written = []
    for label in dict.fromkeys(label for (label, _), study in studies.items() if finished(study) >= args.min_trials):
        learner = LEARNERS[label]
        path = learner.config_path(root)
        entries = yaml.safe_load(path.read_text()) if path.is_file() else {}
        entries = entries or {}
        notes = []
        for (study_label, task), study in studies.items():
            if study_label != label:
                continue
            env_id, grid = parse_task(task)
            kept = "the entry is the earlier one, not from this study" if env_id in entries else "no entry written"
            if finished(study) < args.min_trials:
                notes.append(f"# {env_id}: study {study.study_name} has {finished(study)} finished trials; {kept}.")
                continue
            chosen = choice(study)
            if chosen is None:
                notes.append(f"# {env_id}: no trial of study {study.study_name} has completed; {kept}.")
                continue
            entries[env_id] = chosen_entry(learner, chosen, env_id, grid, args)
            complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
            steps = chosen.steps_to_solve
            outcome = (
                f"solved in {steps:,} env steps"
                if steps is not None
                else f"no trial solved within {args.n_timesteps:,} env steps; this one came closest "
                f"(final error {chosen.final_error:.3f})"
            )
            trials = f"{finished(study)} finished trials, {len(complete)} complete"
            if chosen.source == "trial":
                what = f"trial {chosen.number} of study {study.study_name} ({trials})"
            else:
                beaten = (
                    f"its best trial, {chosen.best_trial[0]}, scored {chosen.best_trial[1]:,.0f}"
                    if chosen.best_trial
                    else "no trial completed"
                )
                what = f"the constructor's defaults, scored as a trial of study {study.study_name} ({trials}; {beaten})"
            notes.append(f"# {env_id}: {what}, score {chosen.value:,.0f}: {outcome}.")
        header = [
            f"# RL Baselines3 Zoo hyperparameters for {learner.label} (--algo {learner.algo}) on the paper's grids.",
            "# Written by `python scripts/tune.py --write-configs` from the Optuna studies in "
            f"{display_path(args.storage_path, ROOT)}",
            "# (docs/tuning_results.md); the objective is steps-to-solve, see scripts/tune.py.",
            "# n_envs and n_timesteps are not tuned; n_timesteps is the comparison's budget.",
            *notes,
        ]
        if learner.placecells:
            header.append(
                "# The place-cell extractor's grid follows the env: scripts/compare.py sets it for every size."
            )
        path.write_text("\n".join(header) + "\n\n" + yaml.safe_dump(entries, sort_keys=False, width=120))
        written.append(path)
    return written


def report(tasks: list[tuple[str, str]], studies: dict[tuple[str, str], optuna.Study]) -> str:
    """One row per study (a study not started yet says so)."""
    rows = [
        "| learner | env | trials finished (complete / pruned / failed) | best score | best steps-to-solve "
        "| best trial | time in trials | best params | defaults: score (steps-to-solve) | chosen |",
        "|---|---|---|---:|---:|---:|---:|---|---:|---|",
    ]
    for label, task in tasks:
        study = studies.get((label, task))
        if study is None:
            rows.append(f"| {label} | {task} | 0 (not started) | - | - | - | - | - | - | - |")
            continue
        chosen = choice(study)
        defaults_text = "not run"
        if chosen is not None and chosen.defaults:
            solved = chosen.defaults["steps_to_solve"]
            defaults_text = f"{chosen.defaults['score']:,.0f} ({f'{solved:,}' if solved else 'unsolved'})"
        chosen_text = "-" if chosen is None else "the defaults" if chosen.source == "defaults" else "best trial"
        states = [t.state for t in study.get_trials(deepcopy=False) if counted(t)]
        counts = [states.count(s) for s in FINISHED]
        complete = counts[0] > 0
        best = study.best_trial if complete else None
        spans = [  # not a trial left running by a killed process: its end is when a later start failed it
            t.datetime_complete - t.datetime_start
            for t in study.trials
            if counted(t) and t.datetime_start and t.datetime_complete
        ]
        wall = sum(span.total_seconds() for span in spans) / 60 if spans else math.nan
        params = (
            ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in best.params.items())
            if best
            else "-"
        )
        steps = best.user_attrs.get("steps_to_solve") if best else None
        rows.append(
            f"| {label} | {task} | {sum(counts)} ({' / '.join(map(str, counts))}) "
            f"| {f'{best.value:,.0f}' if best else '-'} | {f'{steps:,}' if steps else 'unsolved' if best else '-'} "
            f"| {best.number if best else '-'} | {wall:.0f} min | {params} | {defaults_text} | {chosen_text} |"
        )
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--learners", nargs="+", default=list(TUNING_ORDER), choices=list(LEARNERS))
    parser.add_argument("--envs", nargs="+", default=list(TUNING_ENVS), help="env:NXxNY entries")
    parser.add_argument("--n-trials", type=int, default=20, help="finished trials per study")
    parser.add_argument("-n", "--n-timesteps", type=int, default=TUNING_CAP, help="env-step cap of every trial")
    parser.add_argument("--budget", type=int, default=BUDGET, help="the comparison's env-step budget (configs)")
    parser.add_argument("--seed", type=int, default=TUNING_SEED, help="the seed of every trial")
    parser.add_argument("--n-startup-trials", type=int, default=5, help="random trials before TPE; pruner start-up")
    parser.add_argument("--n-warmup-steps", type=int, default=10_000, help="no pruning before this many env steps")
    parser.add_argument("--chunk", type=int, default=5, help="trials per study before moving to the next study")
    parser.add_argument("--storage", type=Path, default=TUNING_STORAGE, help="SQLite file")
    add_runner_arguments(parser, "zoo_configs/optuna/logs")  # --log-folder: the studies' logs
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "tuning_results.md")
    parser.add_argument("--report-only", action="store_true", help="only regenerate the document from the storage")
    parser.add_argument("--write-configs", action="store_true", help="write the best trials into zoo_configs/")
    parser.add_argument(
        "--min-trials",
        type=int,
        help="--write-configs: only studies with this many finished trials (default --n-trials)",
    )
    parser.add_argument("--quick", action="store_true", help="2 trials of A2C on 5x5, 2,000 steps, temporary storage")
    args = parser.parse_args()
    args.min_trials = args.n_trials if args.min_trials is None else args.min_trials
    command = " ".join(["python scripts/tune.py", *sys.argv[1:]])
    if args.quick:
        quick = Path(tempfile.mkdtemp(prefix="tune_quick_"))
        args.learners, args.envs, args.n_trials, args.n_timesteps, args.chunk = (
            ["a2c"],
            ["CameraGrid-v0:5x5"],
            2,
            2000,
            2,
        )
        args.storage, args.log_folder, args.output, args.write_configs = quick / "q.db", quick, quick / "q.md", False
        args.n_startup_trials = 1
    try:
        tasks = [(label, task) for label in args.learners for task in args.envs if parse_task(task)]
    except ValueError as error:
        parser.error(str(error))
    args.storage_path = args.storage if args.storage.is_absolute() else ROOT / args.storage
    args.storage_path.parent.mkdir(parents=True, exist_ok=True)
    args.storage = f"sqlite:///{args.storage_path}"
    args.log_folder = args.log_folder if args.log_folder.is_absolute() else ROOT / args.log_folder
    args.log_folder.mkdir(parents=True, exist_ok=True)

    if not args.report_only:
        from sb3_mac.zoo.train import prepare_optuna_storage

        prepare_optuna_storage(args.storage)
        pending = list(tasks)
        while pending:  # round-robin, one chunk of every unfinished study per round
            jobs = [(label, task, args.chunk, args) for label, task in pending]
            pending = []
            for (label, task, *_), output in map_in_workers(run_chunk, jobs, args.workers):
                if isinstance(output, BaseException):
                    print(f"{label} {task}: {type(output).__name__}: {output}", flush=True)
                    continue
                print(f"{time.strftime('%H:%M:%S')} {label} {task}: {output} finished trials", flush=True)
                if output < args.n_trials:
                    pending.append((label, task))

    studies = {}
    for label, task in tasks:
        with contextlib.suppress(KeyError):
            studies[(label, task)] = optuna.load_study(
                study_name=LEARNERS[label].study_name(*parse_task(task)), storage=args.storage
            )
    if args.write_configs:
        for path in write_configs(studies, args):
            print(f"wrote {display_path(path, ROOT)}")
    table = report(tasks, studies)
    print(table)
    continue_command = "python scripts/tune.py" + (
        f" --storage {display_path(args.storage_path, ROOT)}" if args.quick else ""
    )
    args.output.write_text(
        f"""# Tuning every learner on the same budget (Optuna, steps-to-solve)

Generated by `{command}` (do not edit by hand).

One Optuna study per learner and env, {args.n_trials} finished trials each (complete, pruned or failed),
each trial one training of at most {args.n_timesteps:,} env steps on seed {args.seed} (not one of the
comparison's seeds), the TPE sampler ({args.n_startup_trials} random start-up trials) and the median pruner
(no pruning before {args.n_warmup_steps:,} env steps). Search spaces: the zoo's samplers for PPO, A2C and DQN
(also under the place-cell extractor), `sb3_mac/zoo/hyperparams_opt.py` for FosterAC (its mode fixed per
learner). The exhaustive error is checked every {EVAL_FREQ:,} env steps below {COARSE_EVAL_FROM:,} and every
{COARSE_EVAL_FREQ:,} after, and reported to the pruner; a trial stops once solved (error <= 0.05, every start
reaching the goal) and confirmed at the next check. Score (minimised): the steps-to-solve; for an unsolved trial
`cap * (1 + e / (1 + e))`, with `e` its final exhaustive error, so it ranks below every solved trial.
Each study also scores the constructor's defaults (on the learner's training envs) under the same protocol;
`zoo_configs/` holds each study's choice: its best trial, or the defaults where they scored lower.
Studies: `sqlite:///{display_path(args.storage_path, ROOT)}` (study names `<learner>-<env>-<NX>x<NY>-steps-to-solve`).
A study with fewer than {args.n_trials} finished trials is unfinished: `{continue_command}` continues it.

{table}
"""
    )
    print(f"wrote {display_path(args.output, ROOT)}")


if __name__ == "__main__":
    main()
