"""Tune every algorithm with the zoo's Optuna on the same budget, and record the outcome.

    python scripts/tune.py                    # writes docs/tuning_results.md
    python scripts/tune.py --algos ppo a2c --n-trials 5

Each algorithm gets one ``python -m sb3_mac.train -optimize`` study with the same
number of trials, the same env-step budget per trial, the same evaluation schedule,
sampler and pruner, on one shared SQLite storage. The studies run in parallel, in the
experiment runner's worker pool (``sb3_mac.experiments.runner.map_in_workers``), each
in its own process with its output in ``<log-folder>/tune_<algo>.log``; a study that
exists in the storage is continued, so an interrupted tuning resumes. With
``--report-only`` nothing is trained: the document is regenerated from the stored studies.
The zoo's objective on our envs is the greedy success rate over
``--eval-episodes`` random starts. The best trial of each study is then what the
``zoo_configs/`` entry for ``CameraGrid-v0`` should carry; this script records it, it
does not edit the configs.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import optuna

from sb3_mac.experiments.runner import add_runner_arguments, display_path, map_in_workers

ROOT = Path(__file__).resolve().parents[1]


def study_name(algo: str, env_id: str) -> str:
    return f"{algo}-{env_id}-equal-budget"


def study_command(algo: str, args: argparse.Namespace) -> list[str]:
    """The ``python -m sb3_mac.train`` arguments of one algorithm's study."""
    return [
        "--algo", algo, "--env", args.env, "--env-kwargs", f"grid:({args.grid[0]}, {args.grid[1]})",
        "-optimize", "--n-trials", str(args.n_trials), "-n", str(args.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--eval-episodes", str(args.eval_episodes),
        "--sampler", "tpe", "--pruner", "median", "--n-startup-trials", "3",
        "--storage", args.storage, "--study-name", study_name(algo, args.env),
        "--seed", "0", "--num-threads", "1", "--no-optim-plots", "-f", str(args.log_folder),
    ]  # fmt: skip


def run_study(job: tuple[str, list[str], str]) -> None:
    """One study, in a runner worker: the zoo's ``train -optimize``, its output in ``log``."""
    from sb3_mac.zoo.train import main as zoo_train

    _, argv, log = job
    with open(log, "w") as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        zoo_train(argv)


def study_wall_clock(study: optuna.Study) -> float:
    """Seconds from the first trial's start to the last trial's end, as the storage recorded them."""
    starts = [t.datetime_start for t in study.trials if t.datetime_start]
    ends = [t.datetime_complete for t in study.trials if t.datetime_complete]
    return (max(ends) - min(starts)).total_seconds() if starts and ends else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", default=["foster_ac", "ppo", "a2c", "dqn"])
    parser.add_argument("--env", default="CameraGrid-v0")
    parser.add_argument("--grid", type=int, nargs=2, default=(20, 20))
    parser.add_argument("--n-trials", type=int, default=10)
    parser.add_argument("-n", "--n-timesteps", type=int, default=20_000, help="env steps per trial")
    parser.add_argument("--n-evaluations", type=int, default=2)
    parser.add_argument("--eval-episodes", type=int, default=50)
    add_runner_arguments(parser, "logs/tuning")  # --log-folder: relative to the repository
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "tuning_results.md")
    parser.add_argument("--report-only", action="store_true", help="only regenerate the document from the storage")
    args = parser.parse_args()
    if args.log_folder.is_absolute():
        parser.error(
            f"--log-folder must be relative to the repository (it is named in the document), got {args.log_folder}"
        )
    args.log_folder = ROOT / args.log_folder
    args.log_folder.mkdir(parents=True, exist_ok=True)
    args.storage = f"sqlite:///{args.log_folder / 'tuning.db'}"
    storage_name = f"sqlite:///{display_path(args.log_folder / 'tuning.db', ROOT)}"

    if args.report_only and not (args.log_folder / "tuning.db").is_file():
        parser.error(f"--report-only needs the stored studies, but {storage_name} does not exist; run the tuning first")
    if not args.report_only:
        jobs = [(a, study_command(a, args), str(args.log_folder / f"tune_{a}.log")) for a in args.algos]
        failed = [(job[0], out) for job, out in map_in_workers(run_study, jobs, args.workers) if out is not None]
        for algo, error in failed:
            print(
                f"{algo}: the study failed ({error!r}); see {display_path(args.log_folder / f'tune_{algo}.log', ROOT)}"
            )
        if failed:
            sys.exit(1)

    rows = [
        "| algo | trials complete / pruned | best score (greedy success) | best trial | wall | best params |",
        "|---|---|---:|---:|---:|---|",
    ]
    for algo in args.algos:
        study = optuna.load_study(study_name=study_name(algo, args.env), storage=args.storage)
        complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        pruned = [t for t in study.trials if t.state == optuna.trial.TrialState.PRUNED]
        best = study.best_trial
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in best.params.items())
        rows.append(
            f"| {algo} | {len(complete)} / {len(pruned)} | {best.value:.3f} | {best.number} "
            f"| {study_wall_clock(study):.0f} s | {params} |"
        )
    table = "\n".join(rows)
    print(table)
    args.output.write_text(
        f"""# Equal-budget tuning (zoo Optuna)

Generated by `{" ".join(["python scripts/tune.py", *sys.argv[1:]])}` (do not edit by hand).

Every algorithm: one study of {args.n_trials} trials on {args.env} {args.grid[0]}x{args.grid[1]},
{args.n_timesteps:,} env steps per trial, {args.n_evaluations} evaluations of {args.eval_episodes}
greedy episodes per trial, TPE sampler (3 start-up trials), median pruner, seed 0; the
zoo's own samplers for PPO, A2C and DQN and `sb3_mac/zoo/hyperparams_opt.py` for FosterAC.
The score is the zoo's objective: the greedy success rate at the last evaluation.
Studies: `{storage_name}` (study names `<algo>-{args.env}-equal-budget`).

{table}
"""
    )
    print(f"wrote {display_path(args.output, ROOT)}")


if __name__ == "__main__":
    main()
