"""Compare FosterAC with SB3 baselines, default and tuned, on both units and several grid sizes, and how each scales.

    python scripts/compare.py                     # everything; writes docs/comparison.md and its figures
    python scripts/compare.py --sections comparison --envs CameraGrid-v0:20x20
    python scripts/compare.py --quick             # a small end-to-end check (seconds), prints only (QUICK below)
    python scripts/compare.py --status            # how many planned runs are finished, and what is left
    tensorboard --logdir logs/compare             # every run side by side

Every run goes through the experiment runner (``sb3_mac.experiments``), i.e. the zoo's own training on the batched
``GridVecEnv``, for the learners of ``sb3_mac.experiments.learners``: FosterAC in winner mode (the paper) and in
population mode, and with Dyna-style planning (``planning_steps`` 10 and 100); the tabular learners on the node index
(``sb3_mac.tabular``: Q-learning, Watkins's Q(lambda), Dyna-Q with 10 and 100 planning updates, R-max); PPO and A2C
(``MlpPolicy``), DQN, and PPO and DQN over the place-cell extractor (the features FosterAC sees, on the env's grid).
Each learner has two rows: ``defaults`` (the constructor's defaults, on one env as SB3's own default) and ``tuned``
(its entry for the env in ``zoo_configs/``, written by ``scripts/tune.py``; the configs tuned on 20x20 and 21x21 are
reused at every other size). The comparison does not tune.

Every run has the same budget (``--budget``, 300,000 env steps) and stops once solved. The rows a verdict reads
(FosterAC's, the tabular learners', tuned DQN, and tuned PPO up to 33x25: ``learners.is_verdict_row``) run under the
comparison's solve rule (``learners.COMPARISON_RULE``): the exhaustive error is checked every 250 env steps up to 5,000,
then at spacings growing by 1.1x; a run is solved at the first of 3 consecutive checks with error <= 0.05 and every
start reaching the goal, and goes on for 5 checks after the third (post-solve unlearning). They get ``--seeds`` seeds at
every size. The other rows are legacy rows, recorded once under the earlier rule (a check every 1,000 env steps below
20,000 and every 5,000 after; solved when the next check confirms) with ``--seeds-elsewhere`` seeds off 20x20 and 21x21,
and marked so. The report gives, per env and row, rliable's IQM with a 95% stratified-bootstrap CI of steps-to-solve and
of time-to-solve (the training's CPU seconds, on one thread); an unsolved run counts as the fewest env steps it could
still have solved at (``statistics.censoring_steps``), and where unsolved runs fall in the IQM's middle half it prints
"> x", beside the Kaplan-Meier median and the restricted mean. Each row's ratio to ``--reference`` and every aim are
read on the CI of the IQM ratio (its lower bound), which counts the unsolved runs that would widen it at +inf in every
resample, so that no aim passes on the budget's value; with learning curves and performance profiles. The scaling
section sets steps-to-solve against the number of nodes from 5x5 to 64x48, with local slopes between adjacent sizes and
the ratio at 64x48 against tuned DQN; the traces section runs FosterAC in winner mode at the paper's gamma and at larger
ones, without and with eligibility traces (``sb3_mac.experiments.traces``); the widths section, the shipped FosterAC
config with wider place cells on the scaling grids, a sensitivity study chosen after the scaling runs were seen
(``sb3_mac.experiments.widths``). The report ends with what a round costs: the verdict rows from scratch, and the rerun
a change to FosterAC's module or to one tabular learner's would take (``comparison.round_costs``).

Runs execute in parallel (``--workers``) and are resumable: a finished run is reused, so the command can be
interrupted and run again; ``--report-only`` writes the report from the runs finished so far. Each finished run's
result is also kept in ``docs/data/comparison_runs.jsonl`` (``--record``), which is committed: the whole comparison
takes more CPU hours than one machine session, so it is built up across machines, and the report can be regenerated
(``--report-only``) on any of them. QUICK: ``--quick`` sets its own small plan and refuses the flags it sets (the
learners, rows, envs, seeds, budget, reference and scaling flags): given with it, they end the command with an error.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sb3_mac.experiments.comparison import (
    ALL_SCALING_GRIDS,
    ENVS,
    RECORD,
    REPORT,
    SCALING_ROWS,
    SECTIONS,
    ComparisonSettings,
    check_arguments,
    plan_comparison,
    quick_settings,
    reusable_results,
    run_planned,
    status_table,
)
from sb3_mac.experiments.comparison_report import ReportContext, comparison_report
from sb3_mac.experiments.executor_options import executor_from_args
from sb3_mac.experiments.learners import BUDGET, COMPARED_ROWS, LEARNERS, ROWS
from sb3_mac.experiments.record import RunRecord
from sb3_mac.experiments.runner import add_runner_arguments, display_path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sections", nargs="+", default=list(SECTIONS), choices=list(SECTIONS))
    parser.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    parser.add_argument("--rows", nargs="+", default=list(COMPARED_ROWS), choices=list(ROWS))
    parser.add_argument("--envs", nargs="+", default=list(ENVS), help="env:NXxNY entries of the comparison")
    parser.add_argument("--seeds", type=int, default=10, help="seeds on 20x20 and 21x21")
    parser.add_argument(
        "--traces-seeds", type=int, default=20, help="seeds per (gamma, lambda) pair of the traces section (cheap runs)"
    )
    parser.add_argument("--seeds-elsewhere", type=int, default=5, help="seeds on every other size (and in scaling)")
    parser.add_argument("--budget", type=int, default=BUDGET, help="the same env-step budget for every run")
    parser.add_argument(
        "--reference", default="foster_ac_population:tuned", help="the FosterAC row every ratio is taken to"
    )
    parser.add_argument(
        "--scaling-rows",
        nargs="+",
        default=list(SCALING_ROWS),
        help="<learner>:<row> entries; its baselines are also those the widths section is read against",
    )
    parser.add_argument(
        "--scaling-grids",
        nargs="+",
        default=list(ALL_SCALING_GRIDS),
        help="env:NXxNY entries of the scaling section (default: 5x5 to 64x48 on both envs)",
    )
    add_runner_arguments(parser, "logs/compare")
    parser.add_argument("--report", type=Path, default=ROOT / REPORT)
    parser.add_argument(
        "--record",
        type=Path,
        default=ROOT / RECORD,
        help="the committed record of finished runs (their results, no models): runs it holds are reused, "
        "and every finished run is added to it",
    )
    parser.add_argument("--report-only", action="store_true", help="report the finished runs only; train nothing")
    parser.add_argument(
        "--status",
        action="store_true",
        help="print how many of the planned runs are finished and what is left; train and write nothing",
    )
    parser.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    parser.add_argument(
        "--quick", action="store_true", help="FosterAC and A2C, 3x3/5x5, 3,000 steps; prints only; see QUICK below"
    )
    args = parser.parse_args()
    command = " ".join(["python scripts/compare.py", *sys.argv[1:]])
    try:  # every argument is checked before any work starts, --quick included
        check_arguments(parser, args)
        settings = ComparisonSettings(
            sections=tuple(args.sections), learners=tuple(args.learners), rows=tuple(args.rows),
            pairs=tuple((label, row) for label in args.learners for row in args.rows), envs=tuple(args.envs),
            seeds=args.seeds, traces_seeds=args.traces_seeds, seeds_elsewhere=args.seeds_elsewhere,
            budget=args.budget, reference=args.reference, scaling_rows=tuple(args.scaling_rows),
            scaling_grids=tuple(args.scaling_grids),
        )  # fmt: skip
        if args.quick:
            settings, args.log_folder = quick_settings(settings), args.log_folder / "quick"
        plan = plan_comparison(settings, ROOT)
        if plan.missing_verdict_rows and not (args.quick or args.status or args.report_only):
            raise ValueError(
                f"{len(plan.missing_verdict_rows)} verdict row(s) have no tuned entry in zoo_configs/: "
                f"{'; '.join(plan.missing_verdict_rows)}. Write them first (python scripts/tune.py --rescore "
                "--write-configs), or leave those learners or rows out (--learners, --rows)"
            )
    except ValueError as error:
        parser.error(str(error))
    record = None if args.quick else RunRecord(args.record, root=ROOT)
    if args.status:  # what a round would reuse (the tiered run) and what it would run
        print(status_table(plan.specs, reusable_results(plan.specs, args.log_folder, record)))
        return
    try:
        executor = executor_from_args(args)
    except ValueError as error:
        parser.error(str(error))
    outcome = run_planned(plan, args.log_folder, record, executor, not args.no_tensorboard, args.report_only)
    figures = None if args.quick else args.report.parent
    context = ReportContext(command, args.workers, args.log_folder, record, figures, ROOT)
    report = comparison_report(settings, plan, outcome, context)
    if not args.quick:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(report)
    print(report)
    if not args.quick:
        print(f"wrote {display_path(args.report, ROOT)}")
    if outcome.failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
