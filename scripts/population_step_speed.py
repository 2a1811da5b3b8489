"""FosterAC's population mode with its compiled step (``sb3_mac.foster_ac.population_step``) against the dense
equations it replaced (``sb3_mac.foster_ac.dense_step``), side by side in one process: the same runs through the
experiment runner (the comparison's solve rule and schedule of checks), once with each, alternating which goes first.
It prints each pair's steps-to-solve and final error, which must agree, and the training's CPU seconds, whose ratio
is the speed-up.

    python scripts/population_step_speed.py                       # 4 tasks x 2 seeds, 100,000 env steps at most
    python scripts/population_step_speed.py --tasks NavigationGrid-v0:64x48 --seeds 0 --budget 300000

The learner is ``foster_ac_population`` with its defaults (the paper's rates, Foster et al.'s population mode), one
training env, as the comparison's defaults row runs it.
"""

from __future__ import annotations

import argparse
import tempfile
import warnings

import numpy as np

from sb3_mac.experiments.learner_runs import learner_spec
from sb3_mac.experiments.learners import LEARNERS, parse_task
from sb3_mac.experiments.runner import RunResult, run
from sb3_mac.foster_ac import dense_step, population_step

TASKS = ("CameraGrid-v0:20x20", "NavigationGrid-v0:21x21", "NavigationGrid-v0:33x25", "NavigationGrid-v0:64x48")
STAND_INS = {"act": dense_step.act, "learn": dense_step.learn, "learn_with_traces": dense_step.learn}


def one_run(task: str, seed: int, budget: int, dense: bool) -> RunResult:
    """One run of ``foster_ac_population:defaults`` in this process, by the compiled or the dense step."""
    env_id, grid = parse_task(task)
    spec = learner_spec(LEARNERS["foster_ac_population"], env_id, grid, seed, budget)
    compiled = {name: getattr(population_step, name) for name in STAND_INS}
    if dense:
        for name, function in STAND_INS.items():
            setattr(population_step, name, function)
    try:
        with tempfile.TemporaryDirectory(prefix="population_speed_") as folder:
            return run(spec, folder)
    finally:
        for name, function in compiled.items():
            setattr(population_step, name, function)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="env:NXxNY entries")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--budget", type=int, default=100_000, help="env steps per run at most")
    args = parser.parse_args()
    for task in args.tasks:
        try:
            parse_task(task)  # a bad entry ends the command before any run, naming it
        except ValueError as error:
            parser.error(f"--tasks: {error}")
    if args.budget < 1:
        parser.error(f"--budget must be a positive number of env steps, got {args.budget}")
    warnings.filterwarnings("ignore")
    one_run("CameraGrid-v0:5x5", 0, 2_000, dense=False)  # numba's compilation (or its cache) is not timed
    print(f"foster_ac_population:defaults, 1 env, at most {args.budget:,} env steps per run; CPU s of training only\n")
    print("| task | seed | steps-to-solve compiled / dense | final error compiled / dense | CPU s compiled | "
          "CPU s dense | dense / compiled |")  # fmt: skip
    print("|---|---:|---|---|---:|---:|---:|")
    agree, ratios = 0, {}
    for task in args.tasks:
        for index, seed in enumerate(args.seeds):
            order = (False, True) if index % 2 == 0 else (True, False)
            results = {dense: one_run(task, seed, args.budget, dense) for dense in order}
            fast, slow = results[False], results[True]
            same = fast.steps_to_solve == slow.steps_to_solve and np.isclose(fast.final_error, slow.final_error)
            agree += same
            ratio = slow.train_cpu / fast.train_cpu
            ratios.setdefault(task, []).append(ratio)
            print(f"| {task} | {seed} | {fast.steps_to_solve} / {slow.steps_to_solve} | {fast.final_error:.4f} / "
                  f"{slow.final_error:.4f} | {fast.train_cpu:.1f} | {slow.train_cpu:.1f} | {ratio:.2f}x |",
                  flush=True)  # fmt: skip
    runs = len(args.tasks) * len(args.seeds)
    print(f"\nSteps-to-solve and final error agree in {agree} of {runs} pairs.")
    for task, values in ratios.items():
        print(f"{task}: the dense step takes {np.median(values):.2f}x the compiled step's training CPU (median).")


if __name__ == "__main__":
    main()
