"""Tune every learner of the comparison with Optuna on the same budget, resumably, and record the outcome.

    python scripts/tune.py                          # every learner on both envs, up to 20 trials per study
    python scripts/tune.py --learners ppo dqn --envs CameraGrid-v0:20x20 --n-trials 30
    python scripts/tune.py --report-only            # regenerate docs/tuning_results.md from the storage
    python scripts/tune.py --report-only --write-configs   # and write the winners into zoo_configs/
    python scripts/tune.py --report-only --rescore --write-configs   # rescore the finished studies, then write
    python scripts/tune.py --quick                  # a tiny end-to-end check in a throw-away storage

One Optuna study per learner (``sb3_mac.experiments.learners``) and env, all in one SQLite storage
(``zoo_configs/optuna/tuning.db`` by default, a path relative to the repository, committed with the
configs). Every study gets the same budget: ``--n-trials`` finished trials (complete, pruned or
failed; a study that has them already gets no more, so an interrupted tuning resumes where it
stopped), each trial one training on seed ``--seed`` (not one of the comparison's seeds), the TPE
sampler and the median pruner. The search spaces are the zoo's own samplers
(``rl_zoo3.hyperparams_opt``; FosterAC's is ``sb3_mac/zoo/hyperparams_opt.py``) over the learner's
defaults, widened where they leave out SB3's default (A2C's ``n_steps``, which the zoo starts at 32,
goes down to 5: ``Learner.choices``; such a study's name ends in ``-widened``); PPO's training envs
are searched too (1, 4 or 8: ``Learner.n_envs_choices``); what defines a learner (the place-cell
extractor, FosterAC's mode, Dyna-Q's and FosterAC's planning steps) is fixed.

Each trial is a run of the experiment runner under its learner's tuning protocol
(``Learner.tuning_protocol``): the learners a verdict of the comparison reads (FosterAC's, the
tabular learners, PPO and DQN) are tuned under ``learners.TUNING``, at most the comparison's budget
per trial (``-n`` overrides it) and the comparison's solve rule (a check every 250 env steps up to
5,000, then at spacings growing by 1.1x; solved at the first of 3 consecutive solved checks), in
studies whose names end in ``-full-budget``; the others keep ``learners.LEGACY_TUNING``, as their
studies ran (100,000 env steps; a check every 1,000 env steps below 20,000 and every 5,000 after;
solved when confirmed at the next check). The error of every check after the trial's first update
(and after ``--n-warmup-steps``) is reported to the median
pruner. The objective, minimised, ranks every trial:

- a solved trial scores its steps-to-solve;
- an unsolved one scores ``cap * (1 + e / (1 + e))`` with ``e`` its final exhaustive error: above
  every solved trial, and lower the closer it came.

Each study also scores the learner's constructor defaults, on its training envs (on one where they are
searched), under the same protocol (once, before its first chunk of trials, or on the next invocation for
a study that has its trials already); the outcome is kept in the study (``sb3_mac.experiments.tuning``).

Studies run one after another in chunks of ``--chunk`` trials, round-robin over the studies (so an
interrupted tuning has tried every learner), each study in a worker process of the experiment
runner's pool (``--workers``). ``--write-configs`` writes each study's choice into the entry for its
env of ``zoo_configs/<learner>.yml``: its best trial (the fastest to solve, or, when none solved, the
closest), or the defaults where they scored lower, so that no tuned config is one the tuning saw do
worse than the defaults. DQN's ``exploration_fraction`` is rescaled there so that exploration ends at
the same env step under the comparison's budget (``--budget``) as in the trial.

``--rescore`` is the second stage (``sb3_mac.experiments.tuning_rescore``): each study's 3 best complete trials and
its defaults, each as the config it would be written as, run on 3 fresh seeds (2000-2002: neither the comparison's
nor the tuning seed) for ``--budget`` env steps; the study keeps the outcome and chooses the candidate of the lowest
IQM of steps-to-solve (an unsolved run counting as the budget), so that a config is chosen for the env rather than
for one seed. ``--write-configs`` then writes that choice. Its finished runs are kept in ``--rescore-record``
(``zoo_configs/optuna/rescore_runs.jsonl``, committed with the storage), so that a rescoring longer than one sitting
resumes on another machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from sb3_mac.experiments.executor_options import executor_from_args
from sb3_mac.experiments.learners import (
    BUDGET,
    LEARNERS,
    TUNING_ORDER,
    TUNING_SEED,
    TUNING_STORAGE,
    parse_task,
)
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import add_runner_arguments, display_path
from sb3_mac.experiments.tuning import candidate_name
from sb3_mac.experiments.tuning_configs import write_configs
from sb3_mac.experiments.tuning_report import rescoring_table, tuning_document, tuning_table
from sb3_mac.experiments.tuning_rescore import rescore
from sb3_mac.experiments.tuning_studies import (
    TUNING_ENVS,
    TuningSettings,
    check_arguments,
    finished,
    load_studies,
    tune,
)

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--learners", nargs="+", default=list(TUNING_ORDER), choices=list(LEARNERS))
    parser.add_argument("--envs", nargs="+", default=list(TUNING_ENVS), help="env:NXxNY entries")
    parser.add_argument("--n-trials", type=int, default=20, help="finished trials per study")
    parser.add_argument(
        "-n", "--n-timesteps", type=int, default=None,
        help="env-step cap of every trial (default: each learner's protocol's, the comparison's budget for the "
        "learners a verdict reads)",
    )  # fmt: skip
    parser.add_argument("--budget", type=int, default=BUDGET, help="the comparison's env-step budget (configs)")
    parser.add_argument("--seed", type=int, default=TUNING_SEED, help="the seed of every trial")
    parser.add_argument("--n-startup-trials", type=int, default=5, help="random trials before TPE; pruner start-up")
    parser.add_argument("--n-warmup-steps", type=int, default=10_000, help="no pruning before this many env steps")
    parser.add_argument("--chunk", type=int, default=5, help="trials per study before moving to the next study")
    parser.add_argument("--storage", type=Path, default=TUNING_STORAGE, help="SQLite file")
    parser.add_argument(
        "--storage-url",
        default=None,
        help="an Optuna RDB URL (e.g. postgresql://user@host/optuna) in place of the SQLite file --storage: one "
        "storage that Optuna workers on several machines share (docs/cluster.md)",
    )
    add_runner_arguments(parser, "zoo_configs/optuna/logs")  # --log-folder: the studies' logs
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "tuning_results.md")
    parser.add_argument("--report-only", action="store_true", help="only regenerate the document from the storage")
    parser.add_argument("--write-configs", action="store_true", help="write the best trials into zoo_configs/")
    parser.add_argument(
        "--min-trials",
        type=int,
        help="--write-configs: only studies with this many finished trials (default --n-trials)",
    )
    parser.add_argument(
        "--rescore",
        action="store_true",
        help="rescore each study with --min-trials finished trials: its 3 best trials and its defaults, each on 3 "
        "fresh seeds at --budget, chosen by IQM (sb3_mac.experiments.tuning_rescore); runs under <log-folder>/rescore",
    )
    parser.add_argument(
        "--rescore-record",
        type=Path,
        default=Path("zoo_configs") / "optuna" / "rescore_runs.jsonl",
        help="--rescore: the committed record of its finished runs (results, no models), so that a rescoring "
        "resumes on another machine (a path relative to the repository)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="2 trials of A2C on 5x5, 2,000 steps, temporary storage; it sets --learners, --envs, --n-trials, "
        "--n-timesteps, --chunk, --n-startup-trials, --storage, --output, --log-folder and --write-configs, "
        "so these are refused with it",
    )
    args = parser.parse_args()
    command = " ".join(["python scripts/tune.py", *sys.argv[1:]])
    try:  # every argument is checked before any work starts, --quick included
        check_arguments(parser, args, ROOT)
    except ValueError as error:
        parser.error(str(error))
    if args.quick:
        quick = Path(tempfile.mkdtemp(prefix="tune_quick_"))
        args.learners, args.envs, args.n_trials, args.n_timesteps = ["a2c"], ["CameraGrid-v0:5x5"], 2, 2000
        args.chunk = 2
        args.storage, args.log_folder, args.output, args.write_configs = quick / "q.db", quick, quick / "q.md", False
        args.n_startup_trials = 1
    try:
        tasks = [(label, task) for label in args.learners for task in args.envs if parse_task(task)]
    except ValueError as error:
        parser.error(str(error))
    storage_path = args.storage if args.storage.is_absolute() else ROOT / args.storage
    storage_path.parent.mkdir(parents=True, exist_ok=True)
    log_folder = args.log_folder if args.log_folder.is_absolute() else ROOT / args.log_folder
    log_folder.mkdir(parents=True, exist_ok=True)
    settings = TuningSettings(args.storage_url or f"sqlite:///{storage_path}", storage_path, log_folder, **{
        f.name: getattr(args, f.name) for f in dataclasses.fields(TuningSettings) if hasattr(args, f.name)
        and f.name not in ("storage", "storage_path", "log_folder")
    })  # fmt: skip
    executor = None
    if not args.report_only or args.rescore:
        try:
            executor = executor_from_args(args)
        except ValueError as error:
            parser.error(str(error))
    if not args.report_only:
        tune(tasks, settings, executor)
    studies = load_studies(tasks, settings.storage)
    if args.rescore:
        ready = {key: study for key, study in studies.items() if finished(study) >= settings.configs_min_trials}
        rescore_record = RunRecord(
            args.rescore_record if args.rescore_record.is_absolute() else ROOT / args.rescore_record, root=ROOT
        )
        for (label, task), kept in rescore(
            ready, settings, log_folder / "rescore", executor, record=rescore_record
        ).items():
            best = kept["candidates"][kept["chosen"]]
            name = candidate_name(best)
            print(
                f"{label} {task}: rescored {len(kept['candidates'])} candidates; chose {name}, IQM {best['iqm']:,.0f}"
            )
    if args.write_configs:
        for path in write_configs(studies, settings, ROOT):
            print(f"wrote {display_path(path, ROOT)}")
    table, rescoring = tuning_table(tasks, studies), rescoring_table(tasks, studies)
    print(table)
    quick_storage = f" --storage {display_path(storage_path, ROOT)}" if args.quick else ""
    continue_command = "python scripts/tune.py" + quick_storage
    args.output.write_text(tuning_document(command, settings, table, continue_command, ROOT, rescoring))
    print(f"wrote {display_path(args.output, ROOT)}")


if __name__ == "__main__":
    main()
