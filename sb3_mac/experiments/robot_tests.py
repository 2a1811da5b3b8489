"""The paper's robot tests (Tables 5-14) on the simulated robots, our controller's additions measured against the
paper's protocol, and held-out starts; units trained only on the grid envs.

    python scripts/robot_tests.py           # docs/robot_tests.md and docs/data/robot_tests_trials.jsonl
    python scripts/robot_tests.py --quick   # a smoke run (seconds)

(a) Camera test (Tables 5-11): the landmark at -120 ... 120 deg, five trials each, every (bearing, trial) a start
    of its own; the budget is the paper's 60 s at the profile's slew rate. Success, "Dist" (all trials) and
    "S. error" (successful trials), under the paper's protocol and ours.
(b) Full MAC test (Tables 12-14) on the paper's starts, the paper's protocol: five orientations x five trials;
    the final distance (cm), absolute and as the signed excess over the goal-entry distance.
(c) Our controller on the held-out starts (``sb3_mac.experiments.start_sets``), units of several training seeds.
(d) The ablation: each addition of ours switched on alone against the paper's protocol, then all together.
(e) Threshold coupling and the hand-coded baseline; (f) fine-tuning; (g) PPO and DQN units.

The units are trained once on CameraGrid-v0 / NavigationGrid-v0 (FosterAC with the paper's settings, PPO and DQN
with our zoo configs; ``sb3_mac.experiments.unit_training.mac_unit_training``) and cached under ``--results`` (so a
second run, or an interrupted one, reuses them); the same files, shown by hash, drive every robot. Trial results
are kept there too (``trials.jsonl``, a :class:`~sb3_mac.experiments.robot_trials.TrialRecord`), so an
interrupted run resumes. Writes robot_tests.md, its pictures and ``data/robot_tests_trials.jsonl`` into ``--docs``.

Default folders are relative to the current directory: ``results/robot_tests`` and ``docs`` (run it from the
repository's root to update the published documents).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mac_envs.contract import ENV_IDS, ROBOT_TEST_MAX_TICKS
from sb3_mac.experiments.arguments import at_least
from sb3_mac.experiments.executor_options import add_executor_arguments, executor_from_args
from sb3_mac.experiments.formatting import size_name
from sb3_mac.experiments.robot_test_plan import OTHER_ALGOS, UnitKey, plan_from_args, trial_specs, unit_jobs
from sb3_mac.experiments.robot_trial_runs import run_trials
from sb3_mac.experiments.robot_trials import TrialRecord, Unit, load_unit

#: Where the trials, the units and (quick set) the report go by default: relative to the current directory.
DEFAULT_RESULTS = Path("results") / "robot_tests"
#: Where robot_tests.md and its pictures go by default (not for the quick set): relative to the current directory.
DEFAULT_DOCS = Path("docs")
#: The trial record's file name in ``--results``.
TRIALS_FILE = "trials.jsonl"
#: The per-trial rows the report is made of, in ``<docs>/data/``: committed beside the documents.
ROWS_FILE = "robot_tests_trials.jsonl"


#: The order the parts run in, so that a run cut short by ``--time-limit`` (or an interruption) has the claims first:
#: our controller on the held-out starts (units of the first seed first), the paper-start tests, then the rest.
PART_PRIORITY = ("held_out", "paper", "camera", "baseline", "ablation", "other", "finetune")


def run_priority(tagged: tuple[str, str, Any], unit_of: dict[str, Any]) -> tuple[int, int]:
    """A trial's place in the run order: its part's (:data:`PART_PRIORITY`), then its navigation unit's seed.

    :param tagged: ``(part, controller name, spec)`` from :func:`~sb3_mac.experiments.robot_test_plan.trial_specs`.
    :param unit_of: each unit's key by its hash.
    """
    part, _, spec = tagged
    key = unit_of.get(spec.navigation.digest)
    return PART_PRIORITY.index(part), 0 if key is None else key.seed


def report_row(part: str, name: str, spec: Any, result: Any, unit_of: dict[str, Any]) -> dict[str, Any]:
    """A trial's row for the report: :meth:`~sb3_mac.experiments.robot_trials.TrialResult.row`, its part of the
    report and its controller's name (:func:`~sb3_mac.experiments.robot_test_plan.trial_specs`), and its units'
    training seeds and discount.

    :param part: the part (:data:`~sb3_mac.experiments.robot_test_plan.PARTS`).
    :param name: the controller's name.
    :param spec: the trial.
    :param result: its result.
    :param unit_of: each unit's key by its hash.
    """
    row = result.row(spec)
    row.update(part=part, controller_name=name, seconds=result.seconds)
    for role in ("camera", "navigation"):
        key = unit_of.get(getattr(spec, role).digest)
        row[f"{role}_seed"] = None if key is None else key.seed
        if role == "navigation":
            row["navigation_gamma"] = None if key is None else key.gamma
    return row


def train_job(job: tuple) -> tuple[str, str, float]:
    """Train (or load from the cache) one unit on its grid env: ``(path, hash, exhaustive grid error)``.

    :param job: ``(UnitKey, train_unit keyword arguments, folder)`` (:func:`unit_jobs`).
    """
    from sb3_mac.experiments.unit_training import train_unit

    key, settings, folder = job
    model, path = train_unit(key.algo, key.role, key.grid, folder, seed=key.seed, **settings)
    return str(path), model.mac_hash, model.mac_grid_error


def train_units(jobs: Sequence[tuple], workers: int) -> list[tuple[str, str, float]]:
    """Every job's :func:`train_job` output, in the order of ``jobs``, through the runner's executor
    (in this process with ``workers <= 1``).

    :param jobs: from :func:`unit_jobs`.
    :param workers: worker processes.
    :raises RuntimeError: if a training failed.
    """
    from tqdm import tqdm

    from sb3_mac.experiments.executor import LocalPool
    from sb3_mac.experiments.runner import map_in_workers

    # No single-thread initializer: a training keeps torch's threads, as these units were always trained.
    executor = LocalPool(0 if workers <= 1 or len(jobs) < 2 else workers, initializer=None)
    outputs: list[Any] = [None] * len(jobs)
    index = {id(job): i for i, job in enumerate(jobs)}
    bar = tqdm(map_in_workers(train_job, list(jobs), executor), total=len(jobs), desc="train units", leave=False)
    for job, output in bar:
        if isinstance(output, BaseException):
            raise RuntimeError(f"training {job[0]} failed: {type(output).__name__}: {output}") from output
        outputs[index[id(job)]] = output
    return outputs


def backward_share(unit: Unit) -> float:
    """The share of a navigation unit's off-centre nodes (landmark left or right) whose greedy move is
    "backward", asked through ``predict`` (Table 2: there backward ties with the rotation towards the landmark).

    :param unit: a navigation unit.
    """
    from mac_envs.contract import BACKWARD
    from sb3_mac.mac.mappings import grid_observation
    from sb3_mac.mac.units import act

    model, grid = load_unit(unit), unit.grid
    nodes = [(p, t) for p in range(grid[0]) for t in range(grid[1]) if p != grid[0] // 2]
    return sum(act(model, grid_observation(node, grid)) == BACKWARD for node in nodes) / len(nodes)


# ------------------------------------------------------------------------------------------ main
def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line of the robot tests (``scripts/robot_tests.py``).

    :param argv: the arguments; None: ``sys.argv[1:]``.
    """
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a smoke run: few sizes, angles and seeds")
    parser.add_argument("--robots", nargs="+", default=None, help="profiles to test (default: every shipped one)")
    parser.add_argument(
        "--seeds", type=int, default=None, help="camera-test seeds per bearing, at least 1 (default 5; quick 1)"
    )
    parser.add_argument(
        "--mac-seeds",
        type=int,
        default=None,
        help="full-MAC-test trials per orientation on the paper's starts, at least 1 (default 5, the paper's; quick 1)",
    )
    parser.add_argument(
        "--unit-seeds",
        type=int,
        default=None,
        help="training seeds of the held-out runs' units, at least 1 (default 3; quick 1)",
    )
    parser.add_argument("--no-held-out", action="store_true", help="leave out the held-out starts and the ablation")
    parser.add_argument(
        "--comparison-seeds",
        type=int,
        default=None,
        help="trials per orientation of threshold coupling and the hand-coded baseline (default 3; quick 1)",
    )
    parser.add_argument(
        "--fine-tune-steps",
        type=int,
        default=None,
        help="RobotNavigation-v0 steps of fine-tuning (0: no fine-tuning; default 1000; quick 12)",
    )
    parser.add_argument(
        "--fine-tune-seeds", type=int, default=None, help="fine-tuning seeds per robot (default 3; quick 1)"
    )
    parser.add_argument("--results", default=str(DEFAULT_RESULTS), help="cache folder (default: %(default)s)")
    parser.add_argument(
        "--other-algos",
        nargs="*",
        default=list(OTHER_ALGOS),
        choices=OTHER_ALGOS,
        help="PPO/DQN units in the same controller, beside FosterAC's (default: both; none in the quick set; "
        "'--other-algos' alone: none)",
    )
    parser.add_argument(
        "--other-seeds", type=int, default=None, help="training seeds of each PPO/DQN unit (default 3; quick 1)"
    )
    parser.add_argument("--units", default=None, help="unit cache folder (default: <results>/units)")
    parser.add_argument(
        "--docs", default=None, help="where robot_tests.md and pictures go (default docs/; quick: <results>/quick)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes for the trials (0: this process)")
    add_executor_arguments(parser)
    parser.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help=f"tick limit of a full MAC run, at least 1 (default {ROBOT_TEST_MAX_TICKS}; quick 300)",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="start no trial after this many seconds (0: none, report the recorded ones); report what is done",
    )
    args = parser.parse_args(argv)
    try:  # every number is checked before any work starts, --quick included; a value given is never the default
        at_least(args, 1, "--seeds", "--mac-seeds", "--unit-seeds", "--comparison-seeds", what="seeds")
        at_least(args, 1, "--fine-tune-seeds", "--other-seeds", what="seeds")
        at_least(args, 1, "--max-steps", what="ticks")
        at_least(args, 0, "--fine-tune-steps", "--workers", "--time-limit")
        args.executor = executor_from_args(args)  # what the trials run on: a number of local workers or Ray
        if args.robots:
            from sb3_mac.experiments.simulators import load_robot_profile

            for name in args.robots:  # an unknown name or an unreadable file: one line naming it and the known ones
                load_robot_profile(name)
    except ValueError as error:
        parser.error(str(error))
    if args.docs is None:  # a smoke run never overwrites the published documents
        args.docs = str(Path(args.results) / "quick") if args.quick else str(DEFAULT_DOCS)
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the robot tests and write their report (see the module docstring).

    :param argv: the command line (see :func:`parse_args`); None: ``sys.argv[1:]``.
    :return: the exit status, 0.
    """
    from sb3_mac.evaluation import drawn_move_error
    from sb3_mac.experiments import robot_tests_report as report

    t0 = time.perf_counter()
    args = parse_args(argv)
    plan = plan_from_args(args)
    results = Path(args.results)
    units_dir = Path(args.units) if args.units else results / "units"

    # 1. the units (grid envs only), cached; FosterAC: class defaults; PPO/DQN: our zoo configs
    jobs = unit_jobs(plan, units_dir)
    units: dict[UnitKey, Unit] = {}
    grid_errors: dict[UnitKey, tuple] = {}
    trained = train_units(jobs, 1 if plan.quick else args.workers)
    for (key, _, _), (path, digest, error) in zip(jobs, trained):
        unit = units[key] = Unit(key.algo, key.role, key.grid, path, digest)
        backward = backward_share(unit) if key.role == "navigation" else None
        drawn = drawn_move_error(load_unit(unit), ENV_IDS[key.role], {"grid": tuple(key.grid)})
        grid_errors[key] = (error, backward, drawn)
        print(
            f"{key.algo} {key.role} {size_name(key.grid)} seed {key.seed}"
            + ("" if key.gamma is None else f" gamma {key.gamma}")
            + f": exhaustive grid error {error:.3f} (drawn moves {drawn:.2f})"
            + ("" if backward is None else f", greedy backward at {backward:.0%} of the off-centre nodes")
        )
    unsolved = frozenset(key for key, (error, _, _) in grid_errors.items() if error > 0)

    # 2. the trials
    tagged = trial_specs(plan, units, unsolved)
    unit_of = {unit.digest: key for key, unit in units.items()}
    specs = [spec for _, _, spec in sorted(tagged, key=lambda t: run_priority(t, unit_of))]
    deadline = math.inf if args.time_limit is None else t0 + args.time_limit
    done = run_trials(specs, TrialRecord(results / TRIALS_FILE), args.executor, deadline, keep_order=True)
    rows = [report_row(part, name, spec, done[spec], unit_of) for part, name, spec in tagged if spec in done]
    missing = len(tagged) - len(rows)
    if missing:
        print(
            f"time limit: {missing} of {len(tagged)} trials not run; the report covers the rest (run again to resume)"
        )

    # 3. the report
    command = list(sys.argv[1:] if argv is None else argv)
    written = report.write_report(args.docs, plan, rows, units, grid_errors, command, planned=len(tagged))
    report.write_rows(Path(args.docs) / "data" / ROWS_FILE, rows)
    report.pictures(args.docs, plan, rows, units)
    print(written["summary"])
    print(f"total {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
