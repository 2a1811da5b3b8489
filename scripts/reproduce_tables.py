"""Reproduce the paper's Tables 3 and 4: FosterAC's exhaustive error on all twelve grids.

    python scripts/reproduce_tables.py            # writes docs/reproduction.md
    python scripts/reproduce_tables.py --quick    # two small grids, prints only

For every paper grid size of both simulators and every paper gamma (0.6, 0.7, 0.9),
FosterAC with its default hyperparameters otherwise trains on one env until its
exhaustive error is <= ``--target`` with every start succeeding, or until ``--budget``
env steps, evaluated every ``--eval-freq`` steps. As in the paper, the table reports
the best network of each size (best of the gammas and seeds).
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import gymnasium as gym

import sb3_mac
from mac_envs import CAMERA_GRIDS, NAVIGATION_GRIDS
from sb3_mac.callbacks import ExhaustiveEvalCallback
from sb3_mac.foster_ac import FosterAC

PAPER_GAMMAS = (0.6, 0.7, 0.9)
#: The paper's errors (Tables 3 and 4), for comparison.
PAPER_ERROR = {
    "CameraGrid-v0": dict(zip(CAMERA_GRIDS, (0.0769, 0.0938, 0.18, 0.0991, 0.125, 0.0779))),
    "NavigationGrid-v0": dict(zip(NAVIGATION_GRIDS, (0.1538, 0.1875, 0.1639, 0.1892, 0.19, 0.0799))),
}


def train_one(job: tuple[str, tuple[int, int], float, int, int, int, float]) -> tuple[float, float, int]:
    """Train one network; return (error, success rate, env steps used)."""
    env_id, grid, gamma, seed, budget, eval_freq, target = job
    model = FosterAC("PlaceCellPolicy", gym.make(env_id, grid=grid), gamma=gamma, seed=seed)
    callback = ExhaustiveEvalCallback(
        env_id, {"grid": grid}, eval_freq=eval_freq, max_error=target, stop_when_solved=True
    )
    model.learn(budget, callback=callback)
    if not callback.history or callback.history[-1][0] != model.num_timesteps:
        callback.evaluate()
    steps, result = callback.history[-1]
    return result.error, result.success_rate, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=1, help="runs per size and gamma (the paper made 5)")
    parser.add_argument("--budget", type=int, default=300_000)
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--target", type=float, default=0.02)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--output", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "reproduction.md")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    grids = {"CameraGrid-v0": CAMERA_GRIDS, "NavigationGrid-v0": NAVIGATION_GRIDS}
    if args.quick:
        grids = {"CameraGrid-v0": ((5, 5),), "NavigationGrid-v0": ((5, 5),)}

    jobs = [
        (env_id, grid, gamma, seed, args.budget, args.eval_freq, args.target)
        for env_id, sizes in grids.items()
        for grid in sizes
        for gamma in PAPER_GAMMAS
        for seed in range(args.seeds)
    ]
    results = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = {pool.submit(train_one, job): job for job in jobs}
        for done, future in enumerate(as_completed(futures), 1):
            job, (error, success, steps) = futures[future], future.result()
            results[job] = (error, success, steps)
            print(
                f"[{done}/{len(jobs)}] {job[0]} {job[1]} gamma {job[2]} seed {job[3]}: "
                f"error {error:.4f}, success {success:.3f}, {steps:,} steps",
                flush=True,
            )

    sections = []
    worst_best = 0.0
    for env_id, sizes in grids.items():
        lines = [
            "| grid | paper error | ours, best | best gamma | steps | "
            + " | ".join(f"gamma {g}" for g in PAPER_GAMMAS)
            + " |",
            "|---|---:|---:|---:|---:|" + "---:|" * len(PAPER_GAMMAS),
        ]
        for grid in sizes:
            # Sorted by job (gamma, seed), so that ties go to the lowest gamma whatever order the runs finished in.
            runs = {job: res for job, res in sorted(results.items()) if job[0] == env_id and job[1] == grid}
            best_job, (best_error, best_success, best_steps) = min(runs.items(), key=lambda kv: (kv[1][0], -kv[1][1]))
            worst_best = max(worst_best, best_error)
            per_gamma = []
            for gamma in PAPER_GAMMAS:
                errors = [res[0] for job, res in runs.items() if job[2] == gamma]
                per_gamma.append(f"{min(errors):.4f}")
            lines.append(
                f"| {grid[0]}x{grid[1]} | {PAPER_ERROR[env_id][grid]:.4f} | {best_error:.4f} "
                f"(success {best_success:.2f}) | {best_job[2]} | {best_steps:,} | " + " | ".join(per_gamma) + " |"
            )
        sections.append(f"### {env_id}\n\n" + "\n".join(lines))
    body = "\n\n".join(sections)
    print(body)
    print(f"largest best-of-gammas error: {worst_best:.4f} (target <= {args.target})")
    if args.quick:
        return
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(
        f"""# Reproduction of Tables 3 and 4 (exhaustive error of FosterAC)

Generated by `python scripts/reproduce_tables.py` (do not edit by hand), sb3-mac {sb3_mac.__version__}.

Error = wrong moves per test sample, exhaustively over every non-goal start node (a
move is wrong if it does not reduce the Manhattan distance to the goal). Each network:
FosterAC defaults but gamma, one env, {args.seeds} seed(s) per gamma, trained until
error <= {args.target} with success 1.0 (checked every {args.eval_freq:,} steps) or
{args.budget:,} env steps. "ours, best" is the best network of the size, as the paper's
tables report; "steps" is when it stopped.

{body}

Largest best-of-gammas error over all twelve grids: **{worst_best:.4f}** (target <= {args.target};
the paper's range was 0.077-0.19; the optimum is 0).
"""
    )
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
